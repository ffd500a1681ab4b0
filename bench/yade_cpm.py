# Yade CPM uniaxial compression on a random sphere pack: the per-interaction cost of a
# cohesive-frictional DEM step, the peer of ldpm-run's facet throughput (docs/BENCHMARKS.md).
# Run: yade -n -x -j1 bench/yade_cpm.py STEPS
import sys, time
from yade import pack, utils
from yade.wrapper import *

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 300
O.materials.append(CpmMat(young=30e9, poisson=0.2, frictionAngle=0.5, epsCrackOnset=1e-4,
                          relDuctility=30, sigmaT=3e6, density=2400))
sp = pack.randomDensePack(pack.inAlignedBox((0, 0, 0), (0.1, 0.1, 0.1)), radius=0.004,
                          rRelFuzz=0.3, spheresInCell=2000, returnSpherePack=True, seed=1)
sp.toSimulation()
zs = [b.state.pos[2] for b in O.bodies]
zmin, zmax = min(zs), max(zs)
pos_ids = [b.id for b in O.bodies if b.state.pos[2] > zmax - 0.006]
neg_ids = [b.id for b in O.bodies if b.state.pos[2] < zmin + 0.006]
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=1.5)]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=1.5)],
                    [Ip2_CpmMat_CpmMat_CpmPhys()], [Law2_ScGeom_CpmPhys_Cpm()]),
    NewtonIntegrator(damping=0.2),
    UniaxialStrainer(strainRate=-0.5, axis=2, asymmetry=0, posIds=pos_ids, negIds=neg_ids,
                     crossSectionArea=0.01, blockDisplacements=False, blockRotations=False,
                     setSpeeds=True),
]
O.dt = 0.5 * utils.PWaveTimeStep()
O.step()  # create the cohesive contacts
# after the first step the detection factor returns to 1 (contacts stay)
O.engines[2].geomDispatcher.functors[0].interactionDetectionFactor = 1.0
O.engines[1].boundDispatcher.functors[0].aabbEnlargeFactor = 1.0
O.run(20, True)
n = O.interactions.countReal()
t0 = time.time()
O.run(steps, True)
dt = time.time() - t0
print("YADE %d %d %.6f %.3f" % (len(O.bodies), n, dt / steps, dt / steps / max(n, 1) * 1e9))
