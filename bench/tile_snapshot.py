#!/usr/bin/python3
"""A larger snapshot for timing `eshelby static` and `eshelby moduli`: one
snapshot of a biaxial run, tiled K x K.

  /usr/bin/python3 bench/tile_snapshot.py RUN.h5 FRAME K OUT.h5

Copies K^2 of the snapshot's grains side by side (tile (a, b) shifted by a
widths and b heights, ids offset by (b K + a) N), with their contacts, inside
walls around the whole; OUT.h5 holds just what `eshelby static --frame 0`
reads (h5in.c, snapshot.c). The seams are not a packing's: grains that
touched the inner walls face the next tile's, touching some of them (those new
contacts start with no spring). It is a benchmark of the solver's size, not a
physical state; the run's configuration needs --set grains.n=K^2 N.
"""
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from eshelby_files import open_h5  # noqa: E402


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    src, frame, k, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    with open_h5(src) as f:
        if "observables/eps_yy" not in f:
            sys.exit("tile_snapshot.py: %s is not a biaxial run (no /observables/eps_yy, which "
                     "`eshelby static` reads): tile a snapshot of `eshelby biaxial`'s output" % src)
        pos = f["particles/grains/position/value"][frame]
        vel = f["particles/grains/velocity/value"][frame]
        omega = f["grains/omega/value"][frame]
        radius = f["grains/radius"][:]
        walls = f["particles/grains/box/walls/value"][frame]
        step = f["particles/grains/position/step"][frame]
        time = f["particles/grains/position/time"][frame]
        off = f["contacts/offset"][frame:frame + 2]
        cont = {c: f["contacts/" + c][off[0]:off[1]] for c in ("i", "j", "fn", "ft", "xi")}
        rows = np.searchsorted(f["observables/step"][:], step)
        obs = {o: f["observables/%s/value" % o][rows] for o in ("eps_yy", "ke_trans", "v_right")}
        config = f["parameters"].attrs["config"]
    n = len(radius)
    w, h = walls[2] - walls[0], walls[3] - walls[1]
    tiles = [(a, b) for b in range(k) for a in range(k)]
    tpos = np.concatenate([pos + [a * w, b * h] for a, b in tiles])
    ids = [t * n for t in range(len(tiles))]
    # Contacts by (i, j): each tile's block is already sorted, and tiles come in id order.
    ci = np.concatenate([cont["i"] + o for o in ids])
    cj = np.concatenate([cont["j"] + o for o in ids])
    with h5py.File(out, "w") as g:
        g["particles/grains/position/value"] = tpos[None]
        g["particles/grains/position/step"] = [step]
        g["particles/grains/position/time"] = [time]
        g["particles/grains/velocity/value"] = np.tile(vel, (len(tiles), 1))[None]
        g["grains/omega/value"] = np.tile(omega, len(tiles))[None]
        g["grains/radius"] = np.tile(radius, len(tiles))
        g["particles/grains/box/walls/value"] = [[walls[0], walls[1], walls[0] + k * w, walls[1] + k * h]]
        g["contacts/offset"] = [0, len(ci)]
        g["contacts/i"], g["contacts/j"] = ci, cj
        for c in ("fn", "ft", "xi"):
            g["contacts/" + c] = np.tile(cont[c], len(tiles))
        g["observables/step"] = [step]
        for o, v in obs.items():
            g["observables/%s/value" % o] = [v]
        g.create_group("parameters").attrs["config"] = config
    print("%s: %d grains (%d x %d tiles of frame %d of %s), %d contacts" % (out, k * k * n, k, k, frame, src, len(ci)))


if __name__ == "__main__":
    main()
