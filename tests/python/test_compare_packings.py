"""scripts/compare_packings.py: two sets of packings compared by their summaries and by
regions of their snapshots (no YADE)."""
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from ellipack import analysis

SRC = os.environ.get('ELLIPACK_SOURCE_DIR', os.path.join(os.path.dirname(__file__), '..', '..'))
SCRIPT = os.path.join(SRC, 'scripts', 'compare_packings.py')
SPHERE = math.pi / 6      # φ of a simple cubic lattice of touching spheres


def lattice(without_wall_column=False, n=10):
    """Spheres of diameter 1 on a simple cubic lattice filling the box [0, 10]^3; optionally
    without the column of grains along the wall x = 0 (centres at x = 0.5)."""
    g = np.arange(n) + 0.5
    c = np.array(np.meshgrid(g, g, g, indexing='ij')).reshape(3, -1).T
    if without_wall_column:
        c = c[c[:, 0] > 1]
    return analysis.Snapshot(None, c, np.full((len(c), 3), 0.5), None,
                             container={'kind': 'box', 'lo': [0, 0, 0], 'hi': [n, n, n]})


def run(tmp_path, name, summary, snap):
    d = tmp_path / name
    d.mkdir()
    (d / 'summary.json').write_text(json.dumps(summary))
    snap.to_npz(str(d / 'snapshot.npz'))


def test_two_sets_compared_by_seed_and_by_region(tmp_path):
    full, holed = lattice(), lattice(without_wall_column=True)
    run(tmp_path, 'A_s1', {'phi': 0.60, 'Z': 4.0, 'steps': 100}, full)
    run(tmp_path, 'A_s2', {'phi': 0.62, 'Z': 4.2, 'steps': 120}, full)
    run(tmp_path, 'B_s1', {'phi': 0.58, 'Z': 4.0, 'steps': 90}, holed)
    run(tmp_path, 'Bbis_7', {'seed': 1, 'phi': 0.60, 'Z': 4.0, 'steps': 95}, holed)   # seed from the summary
    run(tmp_path, 'B_s2', {'phi': 0.60, 'Z': 4.1, 'steps': 110}, holed)
    run(tmp_path, 'Bdup_s2', {'phi': 0.60, 'Z': 4.1, 'steps': 110}, holed)   # the same run again: once
    (tmp_path / 'B_s3').mkdir()                                              # no summary: skipped
    out = tmp_path / 'cmp.json'
    p = subprocess.run([sys.executable, SCRIPT, '--a', str(tmp_path / 'A_s*'), '--b', str(tmp_path / 'B_s*'),
                        '--b', str(tmp_path / 'Bbis_*'), '--b', str(tmp_path / 'Bdup_s*'), '--names', 'full,holed',
                        '--regions', '--json', str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert 'B_s3: no summary.json, skipped' in p.stdout
    assert 'Bdup_s2: the same figures as' in p.stdout
    rows = {r['figure']: r for r in json.loads(out.read_text())['rows']}
    phi = rows['phi']
    assert phi['a'][:1] + phi['a'][2:] == [pytest.approx(0.61), 2]
    assert phi['b'][0] == pytest.approx((0.58 + 0.60 + 0.60) / 3) and phi['b'][2] == 3
    # paired: seed 1, 0.60 - mean(0.58, 0.60) = 0.01; seed 2, 0.62 - 0.60 = 0.02
    assert phi['paired'] == [pytest.approx(0.015), pytest.approx(0.005), 2]
    assert rows['Z']['paired'][0] == pytest.approx((0.0 + 0.1) / 2)
    # regions of the lattices: the window (2 diameters from the walls) has every grain in
    # both; the column along x = 0 is 1/10 of the box and of the full-width slab, and 60 of
    # the 384 cells of the wall band (6 layers x 10 grains in its 384 unit cells)
    assert rows['window']['a'][0] == pytest.approx(SPHERE, abs=1e-6)
    assert rows['window']['paired'][0] == pytest.approx(0, abs=1e-6)
    assert rows['column']['a'][0] == pytest.approx(SPHERE, abs=1e-9)
    assert rows['column']['b'][0] == pytest.approx(0.9 * SPHERE, abs=1e-9)
    assert rows['full_width']['paired'][0] == pytest.approx(0.1 * SPHERE, abs=1e-6)
    assert rows['wall_band']['b'][0] == pytest.approx((1 - 60 / 384) * SPHERE, abs=1e-6)
    assert rows['wall_band']['paired'] == [pytest.approx(60 / 384 * SPHERE, abs=1e-6), pytest.approx(0, abs=1e-9), 2]
    # the printed table marks the wall band's paired difference beyond 2 SE
    line = [x for x in p.stdout.splitlines() if x.startswith('| wall_band')][0]
    assert line.endswith('* (2 seeds) |')


def test_a_run_without_a_seed_is_named(tmp_path):
    run(tmp_path, 'A_s1', {'phi': 0.6}, lattice())
    run(tmp_path, 'nameless', {'phi': 0.6}, lattice())
    p = subprocess.run([sys.executable, SCRIPT, '--a', str(tmp_path / 'A_s1'), '--b', str(tmp_path / 'nameless')],
                       capture_output=True, text=True)
    assert p.returncode != 0
    assert 'nameless: no seed' in p.stderr


def test_study_rows_with_their_snapshots(tmp_path):
    """Study jobs' rows (NAME.json with NAME.npz beside it, scripts/study_trends.py): the seed
    from the row, the physical time steps × dt, the regions from the snapshot."""
    for name, seed, steps, dt, snap in (('job_k1_1', 1, 1000, 2e-6, lattice()), ('job_k1_2', 2, 1200, 2e-6, lattice()),
                                        ('job_k2_1', 1, 800, 3e-6, lattice(True)), ('job_k2_2', 2, 900, 3e-6, lattice(True))):
        (tmp_path / (name + '.json')).write_text(json.dumps({'seed': seed, 'phi': 0.6, 'steps': steps, 'dt': dt}))
        snap.to_npz(str(tmp_path / (name + '.npz')))
    out = tmp_path / 'cmp.json'
    p = subprocess.run([sys.executable, SCRIPT, '--a', str(tmp_path / 'job_k2_*.json'), '--b', str(tmp_path / 'job_k1_*.json'),
                        '--regions', '--json', str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    rows = {r['figure']: r for r in json.loads(out.read_text())['rows']}
    # per seed: 800 - 1000 and 900 - 1200 steps; 2.4e-3 - 2e-3 and 2.7e-3 - 2.4e-3 s
    assert rows['steps']['paired'][:1] + rows['steps']['paired'][2:] == [pytest.approx(-250), 2]
    assert rows['time']['paired'][0] == pytest.approx((0.4e-3 + 0.3e-3) / 2)
    assert rows['column']['paired'][0] == pytest.approx(-0.1 * SPHERE, abs=1e-9)
