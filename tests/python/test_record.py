"""VTK time series of the grains (ellipack.record) and the in-motion pictures' helpers."""
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import ellipack
from ellipack import ellipsoid, engines
from ellipack.deposit import Box, Family, Fixed, Mixture, Oblate, Prolate, Stability, Vibration, deposit
from ellipack.record import Recorder, motion_frames, read_frames
from ellipack.vtkdata import read_polydata, snapshot_from_grain_file
from yade.minieigenHP import Quaternion, Vector3
from yade.wrapper import FrictMat

mm = 1e-3
G = 9.81


def pvd_entries(path):
    root = ET.parse(path).getroot()
    assert root.tag == 'VTKFile' and root.get('type') == 'Collection'
    return [(float(d.get('timestep')), d.get('file')) for d in root.iter('DataSet')]


def test_free_fall_series_holds_the_exact_trajectory(O, tmp_path):
    """One ellipsoid falling freely (no contact, no damping): every frame holds the
    leapfrog trajectory exactly, its orientation, semi-axes and family; the .pvd lists
    the frames in time order."""
    O.materials.append(FrictMat(young=1e6, density=1000))
    q = Quaternion(Vector3(1, 2, 0.5), 0.9)
    b = ellipsoid((0.1, 0.2, 1.0), (0.03, 0.02, 0.01), orientation=q)
    O.bodies.append(b)
    O.engines = engines(damping=0, gravity=(0, 0, -G))
    O.dt = 1e-4
    rec = Recorder(str(tmp_path / 'series'), every=25).start(O, families={0: 3})
    O.engines = O.engines[:-1] + [rec.engine(), O.engines[-1]]      # before NewtonIntegrator
    O.run(260, True)
    frames = rec.stop(O)
    assert not any(rec.isEngine(e) for e in O.engines)
    iters = [f['iter'] for f in frames]
    assert iters == [0, 25, 50, 75, 100, 125, 150, 175, 200, 225, 250, 260]
    entries = pvd_entries(rec.pvd)
    assert [e[1] for e in entries] == [f['file'] for f in frames]
    assert [e[0] for e in entries] == pytest.approx([n * O.dt for n in iters], abs=1e-15)
    for f in frames:
        snap = snapshot_from_grain_file(read_polydata(f['path']))
        n = f['iter']
        # NewtonIntegrator: v += a dt, x += v dt; a frame taken in step n + 1 holds the state after n steps
        assert snap.centers[0] == pytest.approx([0.1, 0.2, 1.0 - G * O.dt ** 2 * n * (n + 1) / 2], abs=1e-12)
        assert snap.velocities[0] == pytest.approx([0, 0, -G * O.dt * n], abs=1e-12)
        assert snap.semi_axes[0] == pytest.approx([0.03, 0.02, 0.01], abs=0)
        assert snap.family[0] == 3 and snap.ids[0] == 0
        R = np.array([[q.toRotationMatrix()[i, j] for j in range(3)] for i in range(3)])
        assert snap.rotations[0] == pytest.approx(R, abs=1e-12)
        assert f['mean_speed'] == pytest.approx(G * O.dt * n, abs=1e-12)
    # more steps after stop record nothing
    O.run(50, True)
    assert len(read_frames(rec.directory)) == len(frames)


def test_recorder_rejects_bad_arguments(O, tmp_path):
    for bad in (0, -5, 2.5, True, None):
        with pytest.raises(ValueError, match='every'):
            Recorder(str(tmp_path), every=bad)
    with pytest.raises(ValueError, match='directory'):
        Recorder('', every=10)
    with pytest.raises(RuntimeError, match='start'):
        Recorder(str(tmp_path), every=10).engine()
    with pytest.raises(TypeError, match='Recorder'):
        deposit(tiny_mixture(), Box((0, 0, 0), (12 * mm, 12 * mm, 40 * mm)), targetHeight=8 * mm,
                layerThickness=6.4 * mm, record=str(tmp_path))


def test_resume_drops_frames_after_the_restart_step(O, tmp_path):
    O.materials.append(FrictMat(young=1e6, density=1000))
    O.bodies.append(ellipsoid((0, 0, 1.0), (0.03, 0.02, 0.01)))
    O.engines = engines(damping=0)
    O.dt = 1e-4
    d = str(tmp_path / 's')
    rec = Recorder(d, every=10).start(O)
    O.engines = O.engines[:-1] + [rec.engine(), O.engines[-1]]
    O.run(30, True)
    O.save(str(tmp_path / 'at30.yade'))
    O.run(30, True)
    rec.stop(O)
    assert [f['iter'] for f in read_frames(d)] == [0, 10, 20, 30, 40, 50, 60]
    O.load(str(tmp_path / 'at30.yade'))
    rec2 = Recorder(d, every=10).start(O, resume=True)
    assert [f['iter'] for f in rec2.frames] == [0, 10, 20, 30]
    O.engines = [e for e in O.engines if e.__class__.__name__ != 'PyRunner']
    O.engines = O.engines[:-1] + [rec2.engine(), O.engines[-1]]
    O.run(20, True)
    rec2.stop(O)
    assert [f['iter'] for f in read_frames(d)] == [0, 10, 20, 30, 40, 50]
    assert len(pvd_entries(rec2.pvd)) == 6


def tiny_mixture():
    return Mixture([Family('p', 0.5, Fixed(3 * mm), Prolate(2)),
                    Family('o', 0.5, Fixed(4 * mm), Oblate(1.5))])


def run_tiny(O, **kw):
    args = dict(targetHeight=8 * mm, layerThickness=6.4 * mm, seed=7, progress=None,
                stability=Stability(maxSteps=20000),
                vibration=Vibration(Gamma=1.5, frequency=60, cycles=3, rampCycles=1, final=True))
    args.update(kw)
    return deposit(tiny_mixture(), Box((0, 0, 0), (12 * mm, 12 * mm, 40 * mm)), **args)


def grains(O):
    return np.array([list(b.state.pos) + list(b.state.ori) + list(b.state.vel) for b in O.bodies if b.dynamic])


def test_deposit_records_its_phases_without_changing_the_packing(O, tmp_path):
    run_tiny(O)
    plain = grains(O)
    rec = Recorder(str(tmp_path / 'series'), every=400)
    res = run_tiny(O, record=rec)
    assert np.array_equal(grains(O), plain)                 # recording does not touch the physics
    assert not any(e.__class__.__name__ == 'PyRunner' for e in O.engines)
    frames = read_frames(rec.directory)
    phases = [f['phase'] for f in frames]
    assert phases[0] == 'layer 1' and phases[-1] == 'final relaxation'
    assert {'layer 1', 'layer 2', 'final vibration', 'final relaxation'} <= set(phases)
    # frames every 400 steps, in order, the last at the end of the deposition
    iters = [f['iter'] for f in frames]
    assert all(b > a for a, b in zip(iters, iters[1:]))
    assert iters[-1] == O.iter and sum(1 for i in iters if i % 400) <= 1, [i for i in iters if i % 400]
    entries = pvd_entries(rec.pvd)
    assert len(entries) == len(frames) and all(os.path.exists(os.path.join(rec.directory, f)) for _, f in entries)
    assert os.path.exists(os.path.join(rec.directory, 'grains_container.vtp'))
    # the last frame is the final packing; families by mixture order
    last = snapshot_from_grain_file(read_polydata(frames[-1]['path']))
    final = res.snapshot(O)
    order = np.argsort(last.ids)
    assert np.array_equal(last.ids[order], np.sort(final.ids))
    assert last.centers[order] == pytest.approx(final.centers[np.argsort(final.ids)], abs=1e-15)
    assert np.array_equal(last.family[order], final.family[np.argsort(final.ids)])
    # grains arrive with the layers
    n = [f['n_grains'] for f in frames]
    assert n[0] < n[-1] and n == sorted(n)
    # the moving frames: a falling layer is fast, the final state at rest; the container
    # moves during the vibration only
    mf = motion_frames(rec.directory)
    assert set(mf) == {'falling', 'vibration', 'final'}
    assert mf['falling']['phase'] == 'layer 2' and mf['vibration']['phase'] == 'final vibration'
    assert mf['falling']['mean_speed'] > 50 * mf['final']['mean_speed']
    assert max(abs(f['container_velocity'][2]) for f in frames if f['phase'] == 'final vibration') > 0.01
    assert all(f['container_velocity'] == [0, 0, 0] for f in frames if f['phase'] != 'final vibration')


def test_recorded_checkpointed_run_resumes_to_the_same_series(O, tmp_path):
    full = Recorder(str(tmp_path / 'full_series'), every=500)
    run_tiny(O, checkpointDir=str(tmp_path / 'full'), record=full, vibration=None)
    ref = [(f['iter'], f['phase']) for f in read_frames(full.directory)]

    class Stop(Exception):
        pass

    def interrupt(line):
        if line.startswith('layer 2 of'):
            raise Stop()
    cut = Recorder(str(tmp_path / 'cut_series'), every=500)
    with pytest.raises(Stop):
        run_tiny(O, checkpointDir=str(tmp_path / 'cut'), record=cut, vibration=None, progress=interrupt)
    O.reset()
    run_tiny(O, checkpointDir=str(tmp_path / 'cut'), resume=True, vibration=None,
             record=Recorder(str(tmp_path / 'cut_series'), every=500))
    got = read_frames(str(tmp_path / 'cut_series'))
    # the interrupted run recorded past the checkpoint; the resumed one drops and rewrites those frames
    assert [(f['iter'], f['phase']) for f in got] == ref
    a = snapshot_from_grain_file(read_polydata(got[-1]['path']))
    b = snapshot_from_grain_file(read_polydata(read_frames(full.directory)[-1]['path']))
    assert np.array_equal(a.centers, b.centers)
