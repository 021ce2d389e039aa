# The bulk scene of docs/bulk.md in Yade (Debian package yade), for a side
# by side comparison with tubedem (bench/peers/compare.sh runs both).
#
#   BULK_N=1000 BULK_SETTLE_STEPS=2000 BULK_STEPS=500 yade -n -x bench/peers/yade_bulk.py
#
# Same tubes as tubedem's generator: this file repeats its SplitMix64 draws
# and its layered slots, so tube k has the same length, diameter, yaw and
# place in both codes. Each tube is a chain of 8 grid nodes and 7 grid
# connections (Yade's gridpfacet cylinders: the fibre model of Effeindzourou
# et al. 2016), bonded by CohFrictPhys with bending and twisting moments;
# cylinder-cylinder contacts are GridCoGridCoGeom with Coulomb friction 0.4;
# the box is five walls. E = 1 GPa, density 1000 kg/m^3 of the wall's
# material spread over the solid cross-section Yade's cylinders have
# (density scaled by the wall area over the full disk), dt = 0.8 of Yade's
# p-wave estimate.
#
# Prints CSV lines name,value,unit: dt, ms per step (median of the timed
# blocks), and the pair counts.
import math
import os
import time

from yade import O, utils
from yade.gridpfacet import cylinderConnection
from yade.wrapper import (Bo1_GridConnection_Aabb, Bo1_Sphere_Aabb, Bo1_Wall_Aabb, CohFrictMat,
                          ForceResetter, FrictMat, Ig2_GridConnection_GridConnection_GridCoGridCoGeom,
                          Ig2_GridNode_GridNode_GridNodeGeom6D, Ig2_Wall_Sphere_ScGeom,
                          InsertionSortCollider, InteractionLoop, Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                          Ip2_FrictMat_FrictMat_FrictPhys, Law2_GridCoGridCoGeom_FrictPhys_CundallStrack,
                          Law2_ScGeom6D_CohFrictPhys_CohesionMoment, Law2_ScGeom_FrictPhys_CundallStrack,
                          NewtonIntegrator)

N = int(os.environ.get("BULK_N", "1000"))
SEED = int(os.environ.get("BULK_SEED", "1"))
SETTLE = int(os.environ.get("BULK_SETTLE_STEPS", "2000"))
STEPS = int(os.environ.get("BULK_STEPS", "500"))
BLOCKS = int(os.environ.get("BULK_BLOCKS", "5"))

MASK = (1 << 64) - 1


class SplitMix64:
    """tubedem's generator (src/scenes/bulk.c), bit for bit."""

    def __init__(self, seed):
        self.s = seed & MASK

    def next(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & MASK
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def unit(self):
        return (self.next() >> 11) * 2.0 ** -53

    def range(self, lo, hi):
        return lo + (hi - lo) * self.unit()

    def below(self, n):
        return int(self.unit() * n)


def tubes(n, seed):
    """(centre, axis, length, diameter) of every tube, as tubedem places them."""
    lmin, lmax, dmin, dmax, gap = 0.2, 0.3, 0.004, 0.016, 0.002
    side = 0.35 * math.sqrt(n / 100.0)
    pitch = dmax + gap
    slot_len = lmax + dmax + gap
    room = side - 2 * gap
    n_rows, n_slots = int(math.floor(room / pitch)), int(math.floor(room / slot_len))
    per_layer = n_rows * n_slots
    x0 = 0.5 * (side - n_slots * slot_len)
    y0 = 0.5 * (side - n_rows * pitch)
    r = SplitMix64(seed)
    out, layer = [], 0
    while len(out) < n:
        order = list(range(per_layer))
        for i in range(per_layer, 1, -1):
            j = r.below(i)
            order[i - 1], order[j] = order[j], order[i - 1]
        z = gap + 0.5 * dmax + layer * pitch
        for k in range(per_layer):
            if len(out) == n:
                break
            row, slot = order[k] // n_slots, order[k] % n_slots
            L = r.range(lmin, lmax)
            D = r.range(dmin, dmax)
            rad = 0.5 * D
            across = 0.5 * (pitch - gap)
            smax = min(1.0, (across - rad) / (0.5 * L))
            yaw = r.range(-1.0, 1.0) * math.asin(smax if smax > 0 else 0.0)
            half_along = 0.5 * L * abs(math.cos(yaw)) + rad
            half_across = 0.5 * L * abs(math.sin(yaw)) + rad
            free_along = max(0.0, 0.5 * (slot_len - gap) - half_along)
            free_across = max(0.0, across - half_across)
            u = x0 + (slot + 0.5) * slot_len + r.range(-free_along, free_along)
            v = y0 + (row + 0.5) * pitch + r.range(-free_across, free_across)
            ax, ay = math.cos(yaw), math.sin(yaw)
            if layer % 2 == 0:
                axis, c = (ax, ay, 0.0), (u, v, z)
            else:
                axis, c = (ay, ax, 0.0), (v, u, z)
            out.append((c, axis, L, D))
        layer += 1
    return side, out


side, placed = tubes(N, SEED)
fric = math.atan(0.4)
O.materials.append(CohFrictMat(young=1e9, poisson=0.3, density=1000 * 0.36, frictionAngle=fric,
                               normalCohesion=1e100, shearCohesion=1e100, momentRotationLaw=True,
                               label="node"))
O.materials.append(FrictMat(young=1e9, poisson=0.3, density=1000 * 0.36, frictionAngle=fric,
                            label="conn"))
O.materials.append(FrictMat(young=1e9, poisson=0.3, density=7800, frictionAngle=fric, label="wall"))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_GridConnection_Aabb(), Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop(
        [Ig2_GridNode_GridNode_GridNodeGeom6D(), Ig2_GridConnection_GridConnection_GridCoGridCoGeom(),
         Ig2_Wall_Sphere_ScGeom()],
        [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False),
         Ip2_FrictMat_FrictMat_FrictPhys()],
        [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(), Law2_GridCoGridCoGeom_FrictPhys_CundallStrack(),
         Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.1),
]
for (c, a, L, D) in placed:
    pts = []
    for i in range(8):
        s = -0.5 * L + L * i / 7.0
        pts.append(Vector3(c[0] + s * a[0], c[1] + s * a[1], c[2] + s * a[2]))  # noqa: F821 (yade)
    cylinderConnection(pts, 0.5 * D, nodesIds=[], cylIds=[], intMaterial="node", extMaterial="conn")
for axis, sense, pos in ((2, 1, 0.0), (0, 1, 0.0), (0, -1, side), (1, 1, 0.0), (1, -1, side)):
    O.bodies.append(utils.wall(pos, axis=axis, sense=sense, material="wall"))
O.dt = 0.8 * utils.PWaveTimeStep()
print("yade_dt,%.6g,s" % O.dt)
print("yade_bodies,%d," % len(O.bodies))

O.run(SETTLE, True)
ms = []
for b in range(BLOCKS):
    t0 = time.time()
    O.run(STEPS, True)
    ms.append(1e3 * (time.time() - t0) / STEPS)
ms.sort()
print("yade_ms_per_step,%.4f,ms (median of %d blocks of %d steps after %d steps; min %.4f max %.4f)"
      % (ms[len(ms) // 2], BLOCKS, STEPS, SETTLE, ms[0], ms[-1]))
print("yade_interactions,%d," % len(O.interactions))
print("yade_threads,%d," % O.numThreads)
O.exitNoBacktrace() if hasattr(O, "exitNoBacktrace") else None
