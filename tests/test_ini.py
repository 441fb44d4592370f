#!/usr/bin/python3
"""The scripts' INI reader (scripts/eshelby_files.py, configparser) reads
files as eshelby does (src/config.c, inih):

1. a file eshelby accepts gives the values eshelby takes from it: comment
   lines (; and #), an inline comment (; after a blank or a tab), key: value,
   an indented key, blanks inside [ section ], a comment after a header, a
   section that comes back, CRLF line ends, a UTF-8 byte-order mark;
2. `#` after a value, and `;` without a blank before it, are part of the
   value for both (eshelby then refuses the value);
3. malformed files are refused at the same lines: a key outside any section,
   a line without '=', a header without ']', a key given twice (also in a
   section that comes back).

Usage: test_ini.py ESHELBY WORKDIR
"""
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "scripts"))
from checklist import FAILS, check, eshelby  # noqa: E402
from eshelby_files import IniError, ini_values, read_ini  # noqa: E402

ESHELBY, WORK = sys.argv[1], sys.argv[2]

ACCEPTED = ("; a comment\n# another\n[grains] ; the grains\nn = 512 ; inline\n   seed = 7\n"
            "[contact]\nmu: 0.25\t; after a tab\n[ walls ]\nzeta = 0.5\n[grains]\nr_ratio = 1.25\n")
GIVEN = {("grains", "n"): "512", ("grains", "seed"): "7", ("contact", "mu"): "0.25",
         ("walls", "zeta"): "0.5", ("grains", "r_ratio"): "1.25"}
# (text, the lines both refuse)
MALFORMED = [("n = 5\n[grains]\nbogus\n[contact\nmu = 1\n", {1, 3, 4}),
             ("[grains]\nn = 512\nn: 3\n", {3}),
             ("[grains]\nn = 512\n[contact]\nmu = 1\n[grains]\nn = 600\n", {6})]


def write(name, data):
    path = os.path.join(WORK, name)
    with open(path, "wb") as f:
        f.write(data)
    return path


def c_lines(path):
    """(exit status, the lines eshelby config -c refuses, its stdout)."""
    rc, out, err, _ = eshelby(ESHELBY, ["config", "-c", path])
    lines = {int(m.split(":")[1]) for m in err.splitlines() if m.startswith(path + ":")}
    return rc, lines, out


def py_lines(path):
    try:
        read_ini(path)
        return set()
    except IniError as e:
        return {int(m.split(":")[1]) for m in str(e).splitlines()}


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    for name, data in (("plain.ini", ACCEPTED.encode()),
                       ("crlf.ini", ACCEPTED.replace("\n", "\r\n").encode()),
                       ("bom.ini", b"\xef\xbb\xbf" + ACCEPTED.encode())):
        path = write(name, data)
        rc, lines, out = c_lines(path)
        effective = ini_values(out)
        check(rc == 0 and all(effective[s][k] == v for (s, k), v in GIVEN.items()),
              "%s: eshelby accepts it and takes the values given" % name)
        try:
            mine = read_ini(path)
            got = {(s, k): v for s, keys in mine.items() for k, (v, _) in keys.items()}
        except IniError as e:
            got = str(e)
        check(got == GIVEN, "%s: the reader finds the same values: %s" % (name, got))
    for value in ("0.5 # half", "0.5;x"):
        path = write("value.ini", ("[contact]\nmu = %s\n" % value).encode())
        rc, lines, _ = c_lines(path)
        got = read_ini(path)["contact"]["mu"][0]
        check(rc == 2 and lines == {2} and got == value,
              "mu = %s: part of the value for both (eshelby refuses it at line 2, the reader "
              "reads %r)" % (value, got))
    for k, (text, want) in enumerate(MALFORMED):
        path = write("bad%d.ini" % k, text.encode())
        rc, lines, _ = c_lines(path)
        mine = py_lines(path)
        check(rc == 2 and lines == want and mine == want,
              "%r: refused at lines %s by eshelby, %s by the reader (%s)"
              % (text, sorted(lines), sorted(mine), sorted(want)))
    print("test_ini: %d failures" % len(FAILS))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
