"""Bitwise check of a build: N steps from a saved state, one thread, then the SHA-1 of every
body's position, orientation, velocity, angular velocity, force and torque, with the solver
counters (doc/performance.md: the speed-ups change no result). Run it with each build's
PYTHONPATH on the same state and compare the lines.

    OMP_NUM_THREADS=1 PYTHONPATH=build/py /usr/bin/python3 scripts/check_bitwise.py STATE.yade.gz 1000

A state saved by a build without parking gets the parking callback of this build (so that the
build's own path is the one checked)."""
import hashlib
import struct
import sys


def main(state, steps):
    import ellipack
    ellipack.load()
    from yade import O
    from yade.wrapper import InteractionLoop
    from ellipack.scene import engines
    O.load(state)
    for e in O.engines:
        if isinstance(e, InteractionLoop) and hasattr(engines, 'parkingCallbacks'):
            engines.parkingCallbacks(e)
    for _ in range(steps):
        O.step()
    h = hashlib.sha1()
    for b in O.bodies:
        st = b.state
        vals = list(st.pos) + [st.ori[i] for i in range(4)] + list(st.vel) + list(st.angVel) + list(O.forces.f(b.id)) + list(O.forces.t(b.id))
        h.update(struct.pack('<%dd' % len(vals), *vals))
    counters = [(f.__class__.__name__, f.nSolves, f.nIterations, f.nSeparated) for e in O.engines if isinstance(e, InteractionLoop)
                for f in e.geomDispatcher.functors if hasattr(f, 'nSolves')]
    print('SHA1', h.hexdigest(), 'iter', O.iter, 'real', O.interactions.countReal(), 'interactions', len(O.interactions), counters)


if __name__ == '__main__':
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], int(sys.argv[2]))
