/* export.h: `eshelby export`, one snapshot of a biaxial run or a packing for
 * other viewers.
 *
 * Formats (units L0, T0, p0 as everywhere, docs/PHYSICS.md 1; the 2-D state
 * in 3-D with z = 0):
 *   extxyz  extended XYZ (OVITO, ASE): the comment line holds Lattice
 *           ("W 0 0 0 H 0 0 0 Lz": the box between the walls, W = right -
 *           left, H = top - bottom, Lz = 2 r_max so that every disk fits),
 *           Origin (left, bottom, -Lz / 2), pbc "F F F", Time [T0], Step,
 *           frame, source, eshelby (version, git) and units; Properties
 *           species:S:1 (every grain "H": ASE takes only element symbols),
 *           pos:R:3 [L0], radius:R:1 [L0], velo:R:3 [L0/T0], omega:R:3
 *           (0, 0, omega) [1/T0], then sxx:R:1 syy:R:1 sxy:R:1 (the grain's
 *           Love stress, compression positive [p0]) where the file has them.
 *           Rows in id order. Numbers printed with %.17g: they read back exact.
 *   lammps  a LAMMPS text dump (OVITO; read_dump): TIMESTEP (the step), BOX
 *           BOUNDS ff ff ff (left right, bottom top, -Lz/2 Lz/2), ATOMS id
 *           type x y z radius vx vy vz omegax omegay omegaz [sxx syy sxy];
 *           id = grain id + 1 (LAMMPS ids start at 1), type 1. A dump has no
 *           comment line: the units are those above.
 *   xdmf    OUT.xdmf and OUT.h5 (OUT with .xdmf replaced) for ParaView: grid
 *           "grains" (Polyvertex, XY geometry /grains/position, node
 *           attributes radius, vx, vy, omega, sxx, syy, sxy) and grid
 *           "contacts" (Polyline, one 2-node segment per contact, nodes the
 *           grains of /grains/position; cell attributes fn, ft [p0 L0]): the
 *           force chains. OUT.h5: /grains/{position[N,2], radius[N],
 *           velocity[N,2], omega[N], stress[N,3]}, /contacts/{nodes[c,2]
 *           (grain ids i < j), fn[c], ft[c]} (force on j by i along n and t,
 *           h5out.h), /parameters (source, frame, step, time, the source's
 *           config text, command, version, git, flags). No contacts grid for a
 *           snapshot without contacts.
 * Every output is written to OUT.tmp (and OUT.h5.tmp) and renamed when whole. */
#ifndef ESH_EXPORT_H
#define ESH_EXPORT_H

/* eshelby export --format extxyz|lammps|xdmf INPUT.h5 [--frame K | --strain
 * EPS [--quiet-time]] -o OUT [--force] [-q]: 0 done, 1 writing failed, 2 bad
 * usage or input (nothing written). */
int export_main(int argc, char **argv);

#endif
