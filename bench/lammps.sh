#!/usr/bin/env bash
# Throughput of our step loop against LAMMPS (pair gran/hooke/history, fix
# nve/sphere disc, fix enforce2d) on the same 2-D packing, with the same
# contact constants, time step, skin, friction and number of steps.
#
#   bench/lammps.sh PACKING.h5 [STEPS] [MAXCORES]      defaults: 2000, nproc
#   RUNS=3 bench/lammps.sh PACKING.h5                  median of 3 runs each
#
# PACKING.h5 is `eshelby prepare`'s output (its last snapshot is used). For
# k = 1..MAXCORES it times, interleaved so that the machine's load falls alike
# on both codes:
#   ours     OMP_NUM_THREADS=k build/eshelby bench --from PACKING.h5 (its JSON line)
#   mpi      LAMMPS with k MPI ranks, 1 OpenMP thread each ("Loop time" line)
#   omp      LAMMPS with 1 rank, k OpenMP threads (-sf omp -pk omp k), only when
#            the LAMMPS binary has the OPENMP package (Debian's does not)
# Prints a table of M particle-steps/s and the ratio ours / LAMMPS (> 1: ours
# faster), the contacts per grain both codes see (the check that they run the
# same packing), and writes everything to
# bench/results/lammps-<host>-f<CPUID family>m<model>-<N>.json.
# LAMMPS logs and the data file stay in a folder under /tmp (printed).
# Environment: RUNS (1), MU (0.6), SKIN (0.3 mean radii), WARMUP (10 LAMMPS
# steps before the timed run), LMP (LAMMPS binary; else found on PATH or
# installed with apt-get), MPIFLAGS (added to mpirun's).
# Measure on an otherwise idle machine: MPI ranks spin while they wait, and a
# rank that loses its core to another process stalls the others.
set -euo pipefail
cd "$(dirname "$0")/.."

usage() {
  echo "usage: bench/lammps.sh PACKING.h5 [STEPS] [MAXCORES]   (defaults: 2000, nproc; env RUNS, MU, SKIN, WARMUP, LMP, MPIFLAGS)" >&2
  exit 2
}
[ $# -ge 1 ] && [ $# -le 3 ] || usage
pack=$1
steps=${2:-2000}
maxcores=${3:-$(nproc)}
runs=${RUNS:-1}
mu=${MU:-0.6}
skin=${SKIN:-0.3}
warmup=${WARMUP:-10}
for v in steps maxcores runs warmup; do
  [[ ${!v} =~ ^[1-9][0-9]*$ ]] || { echo "lammps.sh: $v must be a positive whole number, got '${!v}'" >&2; exit 2; }
done
[ -r "$pack" ] || { echo "lammps.sh: cannot read packing '$pack'" >&2; exit 2; }
exe=build/eshelby
[ -x "$exe" ] || { echo "build first: cmake -S . -B build && cmake --build build" >&2; exit 2; }
py=/usr/bin/python3

# Dependencies, installed by this script as every dependency of the project.
apt_install() {
  echo "lammps.sh: installing $* with apt-get" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q "$@" > /dev/null || { apt-get update -q > /dev/null && apt-get install -y -q "$@" > /dev/null; }
}
[ -x "$py" ] && "$py" -c 'import numpy, h5py' 2> /dev/null || apt_install python3 python3-numpy python3-h5py
lmp=${LMP:-}
if [ -z "$lmp" ]; then
  for c in lmp lmp_mpi lmp_serial lammps; do # lmp: the Debian package's binary
    if command -v "$c" > /dev/null; then lmp=$c; break; fi
  done
fi
if [ -z "$lmp" ]; then
  apt_install lammps
  lmp=lmp
fi
command -v mpirun > /dev/null || apt_install openmpi-bin
mpiflags=(--oversubscribe --bind-to none) # bound neither, as our OpenMP threads
[ "$(id -u)" = 0 ] && mpiflags=(--allow-run-as-root "${mpiflags[@]}")
# Extra mpirun flags, e.g. MPIFLAGS="--mca mpi_yield_when_idle 1" on a loaded
# machine, where busy-polling ranks that lose their core can take 100x longer.
read -r -a extra <<< "${MPIFLAGS:-}"
mpiflags+=("${extra[@]}")
has_omp=0
lmp_help=$("$lmp" -h 2> /dev/null || true)
pkgs=$(sed -n '/^Installed packages/,/^List of individual/p' <<< "$lmp_help")
[[ $pkgs =~ (^|[[:space:]])(OPENMP|USER-OMP)([[:space:]]|$) ]] && has_omp=1

work=$(mktemp -d /tmp/eshelby-lammps.XXXXXX)
host=$(hostname -s 2> /dev/null || echo vm)
[ -n "$host" ] || host=vm
mkdir -p bench/results

# The same packing for LAMMPS, and the constants it needs (lammps_vars).
"$py" bench/h5_to_lammps.py "$pack" "$work/packing.data" --json "$work/packing.json" --mu "$mu" --skin "$skin"
mapfile -t lvars < <("$py" -c '
import json, sys
for k, v in json.load(open(sys.argv[1]))["lammps_vars"].items():
    print("-var"); print(k); print(repr(v))' "$work/packing.json")
[ ${#lvars[@]} -gt 0 ] || { echo "lammps.sh: no LAMMPS constants in $work/packing.json" >&2; exit 1; }
n=$("$py" -c 'import json, sys; print(json.load(open(sys.argv[1]))["n"])' "$work/packing.json")

cmds=$work/commands.tsv # label, k, run, output file, command: one line per run
: > "$cmds"
record() { # label k run out cmd...
  local label=$1 k=$2 r=$3 out=$4
  shift 4
  printf '%s\t%s\t%s\t%s\t%s\n' "$label" "$k" "$r" "$out" "$*" >> "$cmds"
}
for r in $(seq "$runs"); do
  for k in $(seq "$maxcores"); do
    out=$work/ours-k$k-r$r.json
    echo "lammps.sh: run $r, $k core(s): ours" >&2
    record ours "$k" "$r" "$out" "OMP_NUM_THREADS=$k $exe bench --from $pack --steps $steps --mu $mu --skin $skin"
    OMP_NUM_THREADS=$k "$exe" bench --from "$pack" --steps "$steps" --mu "$mu" --skin "$skin" \
      > "$out" 2> "$work/ours-k$k-r$r.err" || { cat "$work/ours-k$k-r$r.err" >&2; exit 1; }

    lin=(-nocite -in bench/in.eshelby.lmp -screen none -var data "$work/packing.data"
      -var steps "$steps" -var warmup "$warmup" "${lvars[@]}")
    log=$work/lammps-mpi-k$k-r$r.log
    echo "lammps.sh: run $r, $k core(s): LAMMPS, $k MPI rank(s)" >&2
    record mpi "$k" "$r" "$log" "OMP_NUM_THREADS=1 mpirun ${mpiflags[*]} -np $k $lmp ${lin[*]} -log $log"
    OMP_NUM_THREADS=1 mpirun "${mpiflags[@]}" -np "$k" "$lmp" "${lin[@]}" -log "$log" \
      > "$work/lammps-mpi-k$k-r$r.out" 2>&1 || { tail -20 "$log" "$work/lammps-mpi-k$k-r$r.out" >&2; exit 1; }

    if [ "$has_omp" = 1 ]; then
      log=$work/lammps-omp-k$k-r$r.log
      echo "lammps.sh: run $r, $k core(s): LAMMPS, 1 rank x $k OpenMP threads" >&2
      record omp "$k" "$r" "$log" "OMP_NUM_THREADS=$k $lmp -sf omp -pk omp $k ${lin[*]} -log $log"
      OMP_NUM_THREADS=$k "$lmp" -sf omp -pk omp "$k" "${lin[@]}" -log "$log" \
        > "$work/lammps-omp-k$k-r$r.out" 2>&1 || { tail -20 "$log" >&2; exit 1; }
    fi
  done
done

# Every host of this project's kind is called vm: the file is named after the
# processor's CPUID family and model too, so that hosts do not overwrite each other.
cpuid=$(awk -F': *' '/^cpu family/{f=$2} /^model\t/{m=$2} END{print "f" f "m" m}' /proc/cpuinfo)
result=bench/results/lammps-$host-$cpuid-$n.json
model=$(lscpu 2> /dev/null | sed -n 's/^Model name: *//p' | head -1)
git_rev=$(git rev-parse --short HEAD 2> /dev/null || echo unknown)
git diff --quiet HEAD -- src 2> /dev/null || git_rev="$git_rev+dirty"
"$py" - "$work" "$result" "$steps" "$runs" "$has_omp" "$lmp" "$host" "$model" "$(nproc)" "$git_rev" "$pack" <<'PY'
import json, re, statistics, sys

work, result, steps, runs, has_omp, lmp, host, model, nproc, git_rev, pack = sys.argv[1:]
steps, runs, has_omp = int(steps), int(runs), int(has_omp)
conv = json.load(open(f"{work}/packing.json"))
n = conv["n"]
lv = conv["lammps_vars"]
w = conv["walls"]
b = conv["box"]
# LAMMPS divides the contact virial by the box area; ours is per wall area.
area_ratio = (b["xhi"] - b["xlo"]) * (b["yhi"] - b["ylo"]) / ((w["right"] - w["left"]) * (w["top"] - w["bottom"]))


def fail(msg):
    print(f"lammps.sh: {msg}", file=sys.stderr)
    sys.exit(1)


def parse_lammps(path):
    text = open(path).read()
    loops = re.findall(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    if len(loops) != 2:
        fail(f"{path}: expected 2 'Loop time' lines (warm-up, timed), found {len(loops)}")
    secs, procs, s, atoms = float(loops[1][0]), int(loops[1][1]), int(loops[1][2]), int(loops[1][3])
    if s != steps or atoms != n:
        fail(f"{path}: timed {s} steps with {atoms} atoms, expected {steps} with {n}")
    # Thermo rows of each run: step atoms ke contacts/grain pxx pyy.
    blocks = re.findall(r"^\s*Step Atoms KinEng c_cnmean Pxx Pyy\s*\n((?:\s*\d+(?:\s+\S+){5}\s*\n)+)", text, re.M)
    rows = [[list(map(float, l.split())) for l in blk.strip().splitlines()] for blk in blocks]
    if len(rows) != 2:
        fail(f"{path}: expected the thermo output of 2 runs, found {len(rows)}")
    neighs = re.findall(r"Ave neighs/atom = (\S+)", text)
    builds = re.findall(r"Neighbor list builds = (\d+)", text)
    threads = re.findall(r"with (\d+) MPI tasks x (\d+) OpenMP threads", text)
    version = re.search(r"^LAMMPS \((.*)\)", text, re.M)
    mass = re.search(r"^ESHELBY total mass (\S+)", text, re.M)
    breakdown = re.search(r"(Section \|.*?)\n\n", text[text.rfind("Loop time"):], re.S)
    start, end = rows[0][0], rows[1][-1]
    return {
        "seconds": secs, "procs": procs, "steps": s, "particle_steps_per_s": n * s / secs,
        "mpi_tasks": int(threads[-1][0]) if threads else procs,
        "omp_threads": int(threads[-1][1]) if threads else 1,
        "contacts_per_particle_start": start[3], "contacts_per_particle_end": end[3],
        # LAMMPS's neighbour list is a half list: 2x is our neighbors_per_particle.
        "neighbors_per_particle": 2.0 * float(neighs[-1]) if neighs else None,
        "rebuilds": int(builds[-1]) if builds else None,
        "sigma_xx_start": start[4] * area_ratio, "sigma_yy_start": start[5] * area_ratio,
        "sigma_xx_end": end[4] * area_ratio, "sigma_yy_end": end[5] * area_ratio,
        "total_mass": float(mass.group(1)) if mass else None,
        "version": version.group(1) if version else None,
        "timing_breakdown": breakdown.group(1) if breakdown else None,
        "log": path,
    }


runs_out = []
for line in open(f"{work}/commands.tsv"):
    label, k, r, out, cmd = line.rstrip("\n").split("\t")
    row = {"code": "eshelby" if label == "ours" else "lammps", "variant": label,
           "cores": int(k), "run": int(r), "command": cmd}
    if label == "ours":
        d = json.loads(open(out).read().strip().splitlines()[-1])
        if d["n"] != n or d["steps"] != steps:
            fail(f"{out}: bench ran n={d['n']}, {d['steps']} steps; expected {n}, {steps}")
        # The bench prints dt to 7 digits; LAMMPS got the full value computed alike.
        if abs(d["dt"] - lv["dt"]) > 1e-6 * lv["dt"]:
            fail(f"time steps differ: ours {d['dt']:.7g}, given to LAMMPS {lv['dt']:.7g}")
        row.update(d)
    else:
        row.update(parse_lammps(out))
    runs_out.append(row)

variants = ["ours", "mpi"] + (["omp"] if has_omp else [])
cores = sorted({r["cores"] for r in runs_out})
med = {}
for v in variants:
    for k in cores:
        xs = [r["particle_steps_per_s"] for r in runs_out if r["variant"] == v and r["cores"] == k]
        if xs:
            med[(v, k)] = statistics.median(xs)

print(f"\n{n} grains, {steps} steps, median of {runs} run(s); M particle-steps/s "
      f"(ratio = ours / LAMMPS, > 1: ours faster); {model}, {nproc} cores")
head = f"{'cores':>5} {'ours':>8} {'LAMMPS mpi':>11} {'ratio':>6}"
if has_omp:
    head += f" {'LAMMPS omp':>11} {'ratio':>6}"
print(head)
summary = []
for k in cores:
    o, m = med[("ours", k)], med[("mpi", k)]
    line = f"{k:>5} {o / 1e6:>8.2f} {m / 1e6:>11.2f} {o / m:>6.2f}"
    s = {"cores": k, "ours": o, "lammps_mpi": m, "ratio_mpi": o / m}
    if has_omp:
        p = med[("omp", k)]
        line += f" {p / 1e6:>11.2f} {o / p:>6.2f}"
        s.update(lammps_omp=p, ratio_omp=o / p)
    print(line)
    summary.append(s)
if not has_omp:
    print(f"(LAMMPS omp variant skipped: {lmp} has no OPENMP package)")

# Same system? Contacts per grain and stresses, from the file, LAMMPS and ours.
ours1 = [r for r in runs_out if r["variant"] == "ours"][0]
lmp1 = [r for r in runs_out if r["variant"] == "mpi"][0]
check = {
    "contacts_per_particle": {
        "file": conv["contacts_per_particle"],
        "lammps_start": lmp1["contacts_per_particle_start"],
        "lammps_end": lmp1["contacts_per_particle_end"],
        "ours_end": ours1["contacts_per_particle"],
    },
    "neighbors_per_particle": {"lammps": lmp1["neighbors_per_particle"],
                               "ours": ours1["neighbors_per_particle"]},
    "rebuilds_in_timed_steps": {"lammps": lmp1["rebuilds"], "ours": ours1["rebuilds"]},
    "sigma_xx_end": {"lammps_contacts": lmp1["sigma_xx_end"], "ours_walls": ours1["sigma_xx"]},
    "sigma_yy_end": {"lammps_contacts": lmp1["sigma_yy_end"], "ours_walls": ours1["sigma_yy"]},
    "total_mass": {"file": conv["total_mass"], "lammps": lmp1["total_mass"]},
}
c = check["contacts_per_particle"]
print(f"\ncontacts per grain: file {c['file']:.4f}, LAMMPS start {c['lammps_start']:.4f} / "
      f"end {c['lammps_end']:.4f}, ours end {c['ours_end']:.4f}")
nb = check["neighbors_per_particle"]
print(f"neighbours per grain (list, skin {conv['skin_mean_radii']:g} mean radii): "
      f"LAMMPS {nb['lammps']:.4f}, ours {nb['ours']:.4f}; rebuilds in the timed steps: "
      f"LAMMPS {lmp1['rebuilds']}, ours {ours1['rebuilds']}")
print(f"stress at the end [p0]: LAMMPS contacts sigma_xx {lmp1['sigma_xx_end']:.4f} "
      f"sigma_yy {lmp1['sigma_yy_end']:.4f}; ours walls {ours1['sigma_xx']:.4f} {ours1['sigma_yy']:.4f}")
if abs(c["file"] - c["lammps_start"]) > 1e-6 * c["file"]:  # LAMMPS prints 8 digits
    print("lammps.sh: WARNING: LAMMPS does not start from the file's contacts", file=sys.stderr)

doc = {
    "what": "eshelby bench --from vs LAMMPS gran/hooke/history on the same packing (bench/lammps.sh)",
    "machine": {"host": host, "cpu": model, "nproc": int(nproc)},
    "packing": pack, "n": n, "steps": steps, "runs": runs, "eshelby_git": git_rev,
    "lammps_binary": lmp, "lammps_version": lmp1["version"], "lammps_openmp_package": bool(has_omp),
    "lammps_input": "bench/in.eshelby.lmp", "lammps_vars": lv,
    "converter_command": f"/usr/bin/python3 bench/h5_to_lammps.py {pack} {work}/packing.data "
                         f"--json {work}/packing.json --mu {lv['mu']:g} --skin {conv['skin_mean_radii']:g}",
    "converter": {k: conv[k] for k in ("r_mean", "r_max", "walls", "box", "t_c", "skin_mean_radii",
                                       "defaults", "config_differences", "frame")},
    "summary": summary, "checks": check, "runs_detail": runs_out,
}
with open(result, "w") as f:
    json.dump(doc, f, indent=2)
    f.write("\n")
print(f"\nwrote {result}")
PY
echo "LAMMPS logs and data file: $work" >&2
