"""Issue 25 §2-§4: the numerical index void ratios of Toyoura-like grains, the density
control's calibration, and specimens brought to a target relative density, as a
resumable batch (doc/specimens.md).

  nice /usr/bin/python3 scripts/study_specimens.py --run index -j 2     # e_max, e_min (+ curve)
  nice /usr/bin/python3 scripts/study_specimens.py --run target -j 2    # Dr 30 % and 80 %
  /usr/bin/python3 scripts/study_specimens.py --table                   # tables.md, index.json
  /usr/bin/python3 scripts/study_specimens.py --pictures                # fabric.png, homogeneity.png
  /usr/bin/python3 scripts/study_specimens.py --list                    # the jobs, done or not
  /usr/bin/python3 scripts/study_specimens.py --columns                 # columns.md: SD against grains per slice
  nice /usr/bin/python3 scripts/study_specimens.py --run target-Dr80-r1.5-s11 --side 72   # a wider box


Every job is one deposition (``ellipack.scene.pipeline.specimenRun``) of the
``SPECIMEN`` set-up (Toyoura × K: a box SIDE × SIDE, 2 layers of 12 mm), written as
``<out>/<job>.json`` (default doc/results/specimens); a job whose JSON exists is skipped,
so an interrupted batch is resumed by running the same command. At most ``-j`` jobs run
at once (each in its own process, one thread; logs and snapshots in out/specimens/).

Jobs (names ``<kind>-r<ratio>-s<seed>``):

* ``max``: the loosest protocol (``ellipack.specimen.LOOSEST``: friction 1 on every
  contact, no vibration) -> e_max; for the ratios in CURVE_RATIOS and seed CURVE_SEED it
  then lowers the friction at rest to CURVE_FRICTIONS, one after the other: the control's
  calibration curve (friction, e);
* ``min``: the densest (``DENSEST``: a pour at friction 0.05 on every contact, vibration
  Γ 2, 60 Hz, 20 cycles, damping 0.05 while vibrating) -> e_min;
* ``vib``: the other control measured: the pour at the grains' own friction (0.5), then
  the densest protocol's vibration (Γ 2, 60 Hz, 20 cycles, damping 0.05) -> how dense
  vibration gets at the real friction (aspect ratio 1.5);
* ``pour``: the control's start, a pour at the grains' own friction with NewtonIntegrator
  damping ``d`` (``pour-d<damping>-r<ratio>-s<seed>``);
* ``target``: ``deposit(target=RelativeDensity(Dr, e_min, e_max))`` with the index void
  ratios and the mean curve of the finished ``max`` and ``min`` jobs of that ratio
  (names ``target-Dr<percent>-r<ratio>-s<seed>``; seeds distinct from the index runs').

``--side`` / ``--height`` [mm] run the selected jobs in another box (SIDE × SIDE, filled
to HEIGHT, by default): their names get the suffix ``-box<side>x<height>`` (mm), e.g.
``target-Dr80-r1.5-s11-box72x24``; a target job of another size uses the index void ratios
and curve of the default box's index jobs (the same grains). The tables of the default box
hold its runs only; the runs of other sizes are in the table of homogeneity against size.
"""
import argparse
import glob
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, '..', 'doc', 'results', 'specimens')
WORK = 'out/specimens'
#: the grading's sizes × K: Toyoura's D50 0.2 mm -> 2 mm
K = 10.
SIDE, HEIGHT, LAYER = 0.024, 0.024, 0.012
RATIOS = (1.0, 1.5, 2.0)
INDEX_SEEDS = (1, 2, 3)
TARGET_SEEDS = (11, 12, 13)
TARGETS = (0.30, 0.80)
TARGET_RATIO = 1.5
CURVE_RATIOS = (1.0, 1.5)
#: the control's pour at the grains' own friction: how loose it gets with the deposition's
#: numerical damping (0.3: deposit's default; more: a gentler fall)
POUR_DAMPINGS = (0.3, 0.7)
#: NewtonIntegrator damping of the target runs (pour and stages): see the pour jobs
TARGET_DAMPING = 0.3
#: the index seed whose loosest run also measures the curve (one seed: the control only takes
#: its first step from it, then steps on its own measurements)
CURVE_SEED = 1
CURVE_FRICTIONS = (0.5, 0.3, 0.2, 0.1, 0.05)


def setup(ratio, side=SIDE, height=HEIGHT):
    from ellipack.specimen import SpecimenSetup
    return SpecimenSetup('toyoura', K, ratio, side, height, LAYER)


def sized(job, side=None, height=None):
    """``job`` in a box ``side`` × ``side`` [m] filled to ``height`` [m] (None: the
    default's): its name with the suffix ``-box<side>x<height>`` (mm) when the size is not
    the default (SIDE, HEIGHT)."""
    side = SIDE if side is None else side
    height = HEIGHT if height is None else height
    if not (side > 0 and height > 0):
        raise ValueError('the box side and height must be > 0, got %r, %r' % (side, height))
    base = job.split('-box')[0]
    if (side, height) == (SIDE, HEIGHT):
        return base
    return '%s-box%gx%g' % (base, round(side * 1e3, 3), round(height * 1e3, 3))


def size_of(job):
    """(side, height) [m] of a job name (without a ``-box`` suffix: SIDE, HEIGHT)."""
    if '-box' not in job:
        return SIDE, HEIGHT
    tail = job.split('-box', 1)[1]
    try:
        a, b = tail.split('x')
        side, height = round(float(a) * 1e-3, 9), round(float(b) * 1e-3, 9)
    except ValueError:
        raise ValueError('unknown job %r: the size suffix is -box<side>x<height> in mm' % job) from None
    if not (side > 0 and height > 0):
        raise ValueError('job %r: the box side and height must be > 0' % job)
    return side, height


def default_size(row):
    """True when a result row is of the default box (SIDE × SIDE, HEIGHT)."""
    return (row['setup']['side'], row['setup']['height']) == (SIDE, HEIGHT)


def all_jobs():
    jobs = []
    for r in (TARGET_RATIO,) + tuple(x for x in RATIOS if x != TARGET_RATIO):    # the control's ratio first
        jobs += ['max-r%g-s%d' % (r, s) for s in INDEX_SEEDS] + ['min-r%g-s%d' % (r, s) for s in INDEX_SEEDS]
    jobs += ['target-Dr%d-r%g-s%d' % (round(100 * d), TARGET_RATIO, s) for d in TARGETS for s in TARGET_SEEDS]
    jobs += ['vib-r%g-s%d' % (TARGET_RATIO, s) for s in INDEX_SEEDS[:1]]
    jobs += ['pour-d%g-r%g-s%d' % (d, TARGET_RATIO, s) for d in POUR_DAMPINGS for s in INDEX_SEEDS[:1]]
    return jobs


def parse(job):
    """(kind, ratio, seed, Dr or damping or None) of a job name (its size: :func:`size_of`)."""
    size_of(job)
    parts = job.split('-box')[0].split('-')
    kind, x = parts[0], None
    try:
        if kind == 'target':
            x = int(parts[1][2:]) / 100.
            parts = parts[1:]
        elif kind == 'pour':
            x = float(parts[1][1:])
            parts = parts[1:]
        if kind not in ('max', 'min', 'target', 'vib', 'pour') or len(parts) != 3:
            raise ValueError
        return kind, float(parts[1][1:]), int(parts[2][1:]), x
    except (ValueError, IndexError):
        raise ValueError('unknown job %r (see --list)' % job) from None


def load(out):
    rows = []
    for p in sorted(glob.glob(os.path.join(out, '*.json'))):
        if os.path.basename(p) in ('index.json',):
            continue
        with open(p) as fh:
            rows.append(json.load(fh))
    return rows


def index_of(rows, ratio):
    """IndexVoidRatios and the mean calibration curve of the finished index jobs of ``ratio``."""
    import numpy as np
    from ellipack.specimen import IndexVoidRatios
    rows = [r for r in rows if default_size(r)]
    mx = [r for r in rows if r['kind'] == 'max' and r['ratio'] == ratio]
    mn = [r for r in rows if r['kind'] == 'min' and r['ratio'] == ratio]
    if not mx or not mn:
        return None, None
    iv = IndexVoidRatios.fromRuns([r['report']['e'] for r in mn], [r['report']['e'] for r in mx],
                                  source='scripts/study_specimens.py, %d + %d seeds' % (len(mn), len(mx)))
    curves = [r['curve'] for r in mx if r.get('curve')]
    curve = None
    if curves:
        mus = [c['friction'] for c in curves[0] if c['friction'] > 0]
        curve = [(m, float(np.mean([c['e'] for cc in curves for c in cc if c['friction'] == m]))) for m in mus]
    return iv, curve


def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def run_job(job, out):
    import ellipack
    ellipack.load()
    from yade.wrapper import Omega
    from ellipack import files, specimen as S
    from ellipack.scene.pipeline import specimenRun
    kind, ratio, seed, Dr = parse(job)      # Dr: the target's, or a pour's damping
    side, height = size_of(job)
    O = Omega()
    t0, c0 = time.time(), cpu()
    kw = dict(progress=lambda s: print(s, flush=True))
    target = control = None
    if kind == 'max':
        kw.update(protocol=S.LOOSEST, curveFrictions=CURVE_FRICTIONS if (ratio in CURVE_RATIOS and seed == CURVE_SEED)
                  else ())
    elif kind == 'min':
        kw.update(protocol=S.DENSEST)
    elif kind == 'pour':
        kw.update(damping=Dr)
    elif kind == 'vib':
        kw.update(protocol=S.IndexProtocol('vibrated at the own friction', 0.5, S.DENSEST.vibration))
    else:
        iv, curve = index_of(load(out), ratio)
        if iv is None:
            raise SystemExit('%s needs the finished max and min jobs of ratio %g' % (job, ratio))
        target, control = iv.target(Dr), S.DensityControl(curve=curve)
        kw.update(target=target, control=control, index=iv, damping=TARGET_DAMPING)
    run = specimenRun(setup(ratio, side, height), seed, O=O, **kw)
    res, rep = run['result'], run['report']
    os.makedirs(WORK, exist_ok=True)
    run['snapshot'].to_npz(os.path.join(WORK, job + '.npz'))
    row = {'job': job, 'kind': kind, 'ratio': ratio, 'seed': seed, 'Dr_target': Dr if kind == 'target' else None,
           'damping': Dr if kind == 'pour' else None,
           'setup': setup(ratio, side, height).info(), 'report': rep, 'curve': run['curve'],
           'deposit': {k: v for k, v in res.info().items() if k not in ('layers', 'mixture')},
           'layers': res.layers, 'steps': int(O.iter), 'cpu_s': cpu() - c0, 'wall_s': time.time() - t0,
           'commit': _commit(), 'date': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime()),
           'machine': platform.node()}
    files.write_json(row, os.path.join(out, job + '.json'))
    print('%s: e %.4f ± %.4f, %d grains, %d steps, %.0f CPU-s' % (job, rep['e'], rep['e_se'], rep['n_grains'],
                                                                 O.iter, row['cpu_s']), flush=True)


def _commit():
    try:
        return subprocess.run(['git', '-C', HERE, 'describe', '--always', '--dirty'], capture_output=True,
                              text=True).stdout.strip()
    except OSError:
        return None


def run_batch(jobs, out, n):
    """Run ``jobs`` (skipping those with a JSON), at most ``n`` at a time."""
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    todo = [j for j in jobs if not os.path.exists(os.path.join(out, j + '.json'))]
    print('%d jobs to run, %d already done' % (len(todo), len(jobs) - len(todo)), flush=True)
    os.makedirs(WORK, exist_ok=True)
    running, failed = [], []
    while todo or running:
        while todo and len(running) < n:
            j = todo.pop(0)
            if parse(j)[0] == 'target' and any(parse(r[1])[0] != 'target' for r in running):
                todo.insert(0, j)          # a target job reads the index jobs' results: wait for them
                break
            log = open(os.path.join(WORK, j + '.log'), 'w')
            p = subprocess.Popen([sys.executable, os.path.abspath(__file__), '--job', j, '--out', out],
                                 stdout=log, stderr=subprocess.STDOUT, env=env, stdin=subprocess.DEVNULL)
            running.append((p, j, log, time.time()))
            print('started %s (log %s)' % (j, log.name), flush=True)
        time.sleep(2)
        for r in list(running):
            if r[0].poll() is not None:
                running.remove(r)
                r[2].close()
                ok = r[0].returncode == 0
                print('%s %s after %.0f s' % ('finished' if ok else 'FAILED', r[1], time.time() - r[3]), flush=True)
                if not ok:
                    failed.append(r[1])
    return failed


def tables(out):
    """Markdown tables (mean ± SE over seeds) of the finished jobs; writes tables.md and
    index.json next to them."""
    import numpy as np
    from ellipack import files
    from ellipack.specimen import format_se
    from ellipack.validation import difference, mean_se
    every = load(out)
    rows = [x for x in every if default_size(x)]
    sand = None
    try:
        from ellipack.gradation import sand as _sand
        sand = _sand('toyoura')
    except Exception:
        pass
    L = ['# Specimens of Toyoura-like grains (issue 25): the measured tables', '',
         'Written by `scripts/study_specimens.py --table` from the JSON files of this folder. Toyoura grading × %g '
         '(D50 %.2f mm), box %g × %g mm, targetHeight %g mm in layers of %g mm; mean ± standard error over seeds; '
         'e in the default window (2 mean diameters from the walls and the free top).' %
         (K, (sand.grading.D50 * K * 1e3) if sand else float('nan'), SIDE * 1e3, SIDE * 1e3, HEIGHT * 1e3,
          LAYER * 1e3), '']

    def ms(vals, d=4):
        m, se, n = mean_se(vals)
        return format_se(m, se, d), n

    L += ['## Index void ratios', '',
          '| aspect ratio | grains | e_max (loosest) | seeds | e_min (densest) | seeds | e_max − e_min | '
          'window ok | CPU-s per run (max, min) |', '|---|---|---|---|---|---|---|---|---|']
    index = {}
    for r in RATIOS:
        mx = [x for x in rows if x['kind'] == 'max' and x['ratio'] == r]
        mn = [x for x in rows if x['kind'] == 'min' and x['ratio'] == r]
        if not mx and not mn:
            continue
        emax, nmax = ms([x['report']['e'] for x in mx])
        emin, nmin = ms([x['report']['e'] for x in mn])
        span = '–'
        if mx and mn:
            d, se, _, _ = difference([x['report']['e'] for x in mx],
                            [x["report"]["e"] for x in mn])
            span = format_se(d, se)
            iv, curve = index_of(rows, r)
            index['%g' % r] = {'index': iv.info(), 'curve': curve}
        wok = all(x['report']['window']['quality']['ok'] for x in mx + mn)
        grains = np.mean([x['report']['n_grains'] for x in mx + mn])
        L.append('| %g | %.0f | %s | %d | %s | %d | %s | %s | %.0f, %.0f |'
                 % (r, grains, emax, nmax, emin, nmin, span, 'yes' if wok else 'NO',
                    np.mean([x['cpu_s'] for x in mx]) if mx else float('nan'),
                    np.mean([x['cpu_s'] for x in mn]) if mn else float('nan')))
    if sand:
        L += ['', 'Lab Toyoura (ellipack/data/sands/toyoura.csv: Verdugo & Ishihara 1996, JIS index tests): e_max %.3f, '
              'e_min %.3f, e_max − e_min %.3f. The seed-%d loosest runs of aspect ratios %s also measure the curve '
              'below (their CPU-s are in the mean).' % (sand.e_max, sand.e_min, sand.e_max - sand.e_min, CURVE_SEED,
                                                         ', '.join('%g' % r for r in CURVE_RATIOS))]
    cv = [x for x in rows if x['kind'] == 'max' and x.get('curve')]
    mus = sorted({c['friction'] for x in cv for c in x['curve']}, reverse=True)
    L += ['', '## The control\'s calibration: e at rest after the loosest pour (friction 1), friction lowered step by '
          'step', '', '| aspect ratio | seed | μ = 1 (the pour) | ' + ' | '.join('μ = %g' % m for m in mus) + ' |',
          '|---|---|---|' + '---|' * len(mus)]
    for x in sorted(cv, key=lambda x: (x['ratio'], x['seed'])):
        by = {c['friction']: c for c in x['curve']}
        cells = ['%.4f%s (%d steps)' % (by[m]['e'], '' if by[m]['atRest'] else ', not at rest', by[m]['steps'])
                 if m in by else '–' for m in mus]
        L.append('| %g | %d | %.4f | %s |' % (x['ratio'], x['seed'], x['report']['e'], ' | '.join(cells)))
    vb = [x for x in rows if x['kind'] == 'vib']
    if vb:
        iv = index_of(rows, TARGET_RATIO)[0]
        e = [x['report']['e'] for x in vb]
        m, se, n = mean_se(e)
        L += ['', '## The other control: vibration at the grains\' own friction (aspect ratio %g)' % TARGET_RATIO, '',
              '| protocol | seeds | e | Dr against the index void ratios | 10-slice SD | CPU-s per run |',
              '|---|---|---|---|---|---|',
              '| pour at friction 0.5, then Γ 2, 60 Hz, 20 cycles, damping 0.05 | %d | %s | %s | %s | %.0f |'
              % (n, format_se(m, se), format_se(iv.relativeDensity(m), iv.relativeDensitySE(m, se), 3) if iv else '–',
                 ms([x['report']['homogeneity']['sd'] for x in vb])[0], np.mean([x['cpu_s'] for x in vb]))]
    po = [x for x in rows if x['kind'] == 'pour']
    if po:
        iv = index_of(rows, TARGET_RATIO)[0]
        L += ['', '## The control\'s start: pours at the grains\' own friction (aspect ratio %g)' % TARGET_RATIO, '',
              '| NewtonIntegrator damping | seeds | e | Dr | steps | CPU-s |', '|---|---|---|---|---|---|']
        for dmp in sorted({x['damping'] for x in po}):
            xs = [x for x in po if x['damping'] == dmp]
            m, se, n = mean_se([x['report']['e'] for x in xs])
            L.append('| %g | %d | %s | %s | %.0f | %.0f |'
                     % (dmp, n, format_se(m, se), format_se(iv.relativeDensity(m), iv.relativeDensitySE(m, se), 3)
                        if iv else '–', np.mean([x['steps'] for x in xs]), np.mean([x['cpu_s'] for x in xs])))
    tg = [x for x in rows if x['kind'] == 'target']
    if tg:
        L += ['', '## Specimens at a target relative density (aspect ratio %g)' % TARGET_RATIO, '',
              '| seed | Dr target | e target | e reached | e − target | Dr reached | stages | friction at the end of '
              'the control | 10-slice SD of e (sampling alone) | bottom-to-top change of e | grains | steps | CPU-s |',
              '|---|---|---|---|---|---|---|---|---|---|---|---|---|']
        for x in sorted(tg, key=lambda x: (x['Dr_target'], x['seed'])):
            d, rep = x['deposit']['density'], x['report']
            h = rep['homogeneity']
            st = d['stages']
            kept = [g for g in st if not g.get('undone')]
            undone = len(st) - len(kept)
            L.append('| %d | %.2f | %.4f | %.4f | %+.4f | %s | %s | %.3g | %.4f (%.4f) | %s | %d | %d | %.0f |'
                     % (x['seed'], x['Dr_target'], d['target']['e'], d['e'], d['e'] - d['target']['e'],
                        format_se(rep['Dr'], rep['Dr_se'], 3),
                        '%d' % (len(st) - 1) + (' (%d undone)' % undone if undone else ''), kept[-1]['friction'], h['sd'],
                        h['noise_sd'], format_se(h['change'], h['change_se']), rep['n_grains'], x['steps'],
                        x['cpu_s']))
        L += ['', '| Dr target | seeds | e − target | all within ±0.005 | 10-slice SD | sampling SD | long axes: D_zz | '
              'inclination [°] | contacts: D_zz | magnitude |', '|---|---|---|---|---|---|---|---|---|---|']
        for Dr in TARGETS:
            xs = [x for x in tg if x['Dr_target'] == Dr]
            if not xs:
                continue
            dev = [x['deposit']['density']['e'] - x['deposit']['density']['target']['e'] for x in xs]
            fl = [x['report']['fabric']['long_axes'] for x in xs]
            fc = [x['report']['fabric']['contact_normals'] for x in xs]
            L.append('| %.2f | %d | %s | %s | %s | %s | %s | %s | %s | %s |'
                     % (Dr, len(xs), ms(dev)[0], 'yes' if all(abs(v) <= 0.005 for v in dev) else 'NO',
                        ms([x['report']['homogeneity']['sd'] for x in xs])[0],
                        ms([x['report']['homogeneity']['noise_sd'] for x in xs])[0],
                        ms([f['vertical'] for f in fl], 3)[0], ms([f['inclination_deg'] for f in fl], 1)[0],
                        ms([f['vertical'] for f in fc], 3)[0], ms([f['magnitude'] for f in fc], 3)[0]))
    L += ['', '## Fabric of the index states', '',
          '| aspect ratio | state | seeds | long axes: D_zz | inclination [°] (isotropic 32.7) | contacts: D_zz | '
          'contacts: magnitude |', '|---|---|---|---|---|---|---|']
    for r in RATIOS:
        for kind, name in (('max', 'loosest'), ('min', 'densest')):
            xs = [x for x in rows if x['kind'] == kind and x['ratio'] == r]
            if not xs:
                continue
            fl = [x['report']['fabric']['long_axes'] for x in xs if x['report']['fabric']['long_axes']]
            fc = [x['report']['fabric']['contact_normals'] for x in xs]
            L.append('| %g | %s | %d | %s | %s | %s | %s |'
                     % (r, name, len(xs), ms([f['vertical'] for f in fl], 3)[0] if fl else '–',
                        ms([f['inclination_deg'] for f in fl], 1)[0] if fl else '–',
                        ms([f['vertical'] for f in fc], 3)[0], ms([f['magnitude'] for f in fc], 3)[0]))
    L += size_table(every)
    text = '\n'.join(L) + '\n'
    with open(os.path.join(out, 'tables.md'), 'w') as fh:
        fh.write(text)
    files.write_json({'setup': {'sand': 'toyoura', 'k': K, 'side': SIDE, 'height': HEIGHT, 'layer': LAYER},
                      'ratios': index}, os.path.join(out, 'index.json'))
    print(text)


def size_table(rows):
    """The section 'homogeneity against the specimen size' (lines of tables.md): the target
    runs of every box, grouped by box and Dr, when any is not of the default box (none:
    no lines, so the other tables alone are as before)."""
    import numpy as np
    from ellipack.specimen import format_se
    from ellipack.validation import mean_se
    tg = [x for x in rows if x['kind'] == 'target']
    if all(default_size(x) for x in tg):
        return []

    def ms(vals, d=4):
        m, se, n = mean_se(vals)
        return format_se(m, se, d)

    def per_slice(x):
        h = x['report']['homogeneity']
        return x['report']['window']['quality']['grains'] / h['slices']

    L = ['', '## Homogeneity against the specimen size (aspect ratio %g)' % TARGET_RATIO, '',
         'Target runs of every box (side × side, filled to targetHeight; the same grading, control and index void '
         'ratios: those of the %g × %g mm box). Grains per slice: the grain volume in a slice of the window over '
         'the mean grain volume. Expected SD: the %g mm box\'s mean 10-slice SD at that Dr × √(its grains per slice '
         '/ these): what sampling alone predicts if SD falls like 1/√(grains per slice). Issue 25\'s bound: SD ≤ 0.01.'
         % (SIDE * 1e3, SIDE * 1e3, SIDE * 1e3), '',
         '| box [mm] | Dr target | seeds | grains | grains per slice | slice thickness [mean d] | e − target | '
         '10-slice SD of e | sampling SD | expected SD | SD ≤ 0.01 | CPU-s per run |',
         '|---|---|---|---|---|---|---|---|---|---|---|---|']
    sizes = sorted({(x['setup']['side'], x['setup']['height']) for x in tg})
    for Dr in TARGETS:
        ref = [x for x in tg if x['Dr_target'] == Dr and default_size(x)]
        sd0 = np.mean([x['report']['homogeneity']['sd'] for x in ref]) if ref else float('nan')
        n0 = np.mean([per_slice(x) for x in ref]) if ref else float('nan')
        for side, height in sizes:
            xs = [x for x in tg if x['Dr_target'] == Dr and (x['setup']['side'], x['setup']['height']) == (side, height)]
            if not xs:
                continue
            n = np.mean([per_slice(x) for x in xs])
            sds = [x['report']['homogeneity']['sd'] for x in xs]
            L.append('| %g × %g × %g | %.2f | %d | %.0f | %.0f | %.2f | %s | %s | %s | %.4f | %d of %d | %.0f |'
                     % (side * 1e3, side * 1e3, height * 1e3, Dr, len(xs),
                        np.mean([x['report']['n_grains'] for x in xs]), n,
                        np.mean([x['report']['homogeneity']['slice_thickness_d'] for x in xs]),
                        ms([x['deposit']['density']['e'] - x['deposit']['density']['target']['e'] for x in xs]),
                        ms(sds), ms([x['report']['homogeneity']['noise_sd'] for x in xs]), sd0 * math.sqrt(n0 / n),
                        sum(v <= 0.01 for v in sds), len(sds), np.mean([x['cpu_s'] for x in xs])))
    return L


def columns(out, work=WORK, divisions=(1, 2, 3, 4)):
    """The 10-slice SD of e against grains per slice within each target run: its window
    cut laterally into c × c columns (c in ``divisions``), each column's own 10-slice
    profile (``specimen.homogeneity`` of the column, full height); per run and c the
    RMS of the columns' SDs and their mean grains per slice, with SD × √(grains per
    slice) (constant when the slices differ by sampling alone). Reads the snapshots
    ``<work>/<job>.npz``; writes ``columns.md`` beside the JSON files."""
    import numpy as np
    from ellipack.snapshot import Snapshot
    from ellipack.specimen import homogeneity
    from ellipack.validation import window_quality
    rows = sorted((r for r in load(out) if r['kind'] == 'target'),
                  key=lambda x: (x['Dr_target'], x['setup']['side'], x['setup']['height'], x['seed']))
    L = ['# The 10-slice SD of e against grains per slice, within each target run (issue 25)', '',
         'Written by `scripts/study_specimens.py --columns` from the snapshots of the target runs (%s/<job>.npz) and the '
         'JSON files of this folder. The default window of each run cut laterally into c × c columns, each column\'s '
         'own 10 slices (full window height); SD: the RMS over the columns of their 10-slice SD of e; grains per '
         'slice: the grain volume in a slice of a column over the mean grain volume. If the slices differ by sampling '
         'alone, SD × √(grains per slice) is the same for every c and box at one Dr.' % work, '',
         '| job | box [mm] | Dr target | c × c columns | column width [mm] | grains per slice | SD of e | '
         'SD × √(grains per slice) |', '|---|---|---|---|---|---|---|---|']
    for x in rows:
        p = os.path.join(work, x['job'] + '.npz')
        if not os.path.exists(p):
            print('%s: no snapshot %s, skipped' % (x['job'], p))
            continue
        snap = Snapshot.from_npz(p)
        lo, hi = np.asarray(x['report']['window']['lo'], float), np.asarray(x['report']['window']['hi'], float)
        for c in divisions:
            e = [np.linspace(lo[k], hi[k], c + 1) for k in (0, 1)]
            sds, per = [], []
            for i in range(c):
                for j in range(c):
                    l, h = lo.copy(), hi.copy()
                    l[0], h[0], l[1], h[1] = e[0][i], e[0][i + 1], e[1][j], e[1][j + 1]
                    hm = homogeneity(snap, (l, h), cells=1)
                    sds.append(hm['sd'])
                    per.append(window_quality(snap, (l, h))['grains'] / hm['slices'])
            sd, n = math.sqrt(float(np.mean(np.square(sds)))), float(np.mean(per))
            L.append('| %s | %g × %g × %g | %.2f | %d × %d | %.1f | %.0f | %.4f | %.3f |'
                     % (x['job'], x['setup']['side'] * 1e3, x['setup']['side'] * 1e3, x['setup']['height'] * 1e3,
                        x['Dr_target'], c, c, (hi[0] - lo[0]) / c * 1e3, n, sd, sd * math.sqrt(n)))
    text = '\n'.join(L) + '\n'
    with open(os.path.join(out, 'columns.md'), 'w') as fh:
        fh.write(text)
    print(text)


def pictures(out):
    """doc pictures from the target runs (snapshots in out/specimens): fabric.png (|u_z| of
    long axes and contact normals at Dr 30 % and 80 %, and of the index states) and
    homogeneity.png (the slices' e of each target run)."""
    from ellipack import plots
    from ellipack.snapshot import Snapshot
    from ellipack.specimen import long_axes
    rows = {r['job']: r for r in load(out) if default_size(r)}
    series, profiles, targets = [], [], []
    picks = [('max-r%g-s1' % TARGET_RATIO, 'loosest (e_max)'), ('min-r%g-s1' % TARGET_RATIO, 'densest (e_min)')]
    picks += [('target-Dr%d-r%g-s%d' % (round(100 * d), TARGET_RATIO, TARGET_SEEDS[0]), 'Dr %d %%' % round(100 * d))
              for d in TARGETS]
    for job, label in picks:
        p = os.path.join(WORK, job + '.npz')
        if not os.path.exists(p) or job not in rows:
            continue
        snap = Snapshot.from_npz(p)
        u, ok = long_axes(snap.semi_axes, snap.rotations)
        series.append({'label': label, 'long_axes': u[ok], 'normals': snap.contact_normals})
    for job, r in sorted(rows.items()):
        if r['kind'] == 'target':
            profiles.append(('Dr %d %% s%d' % (round(100 * r['Dr_target']), r['seed']), r['report']['homogeneity']))
            targets.append(r['deposit']['density']['target']['e'])
    if series:
        print(plots.plot_fabric(series, os.path.join(out, 'fabric.png'),
                                title='Toyoura x %g, aspect ratio %g: |u_z| of long axes and contact normals'
                                % (K, TARGET_RATIO)))
    if profiles:
        print(plots.plot_homogeneity(profiles, os.path.join(out, 'homogeneity.png'), target=targets))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--run', help="jobs to run: 'index', 'target', 'all' or comma-separated job names")
    ap.add_argument('-j', '--jobs', type=int, default=1, help='at most this many jobs at once (<= 2 on this machine)')
    ap.add_argument('--job', help=argparse.SUPPRESS)
    ap.add_argument('--out', default=OUT)
    ap.add_argument('--side', type=float, help='box side [mm] of the jobs run or listed (default %g: the index '
                    'runs\' box); another size adds -box<side>x<height> to the job names' % (SIDE * 1e3))
    ap.add_argument('--height', type=float, help='targetHeight [mm] of the jobs run or listed (default %g)'
                    % (HEIGHT * 1e3))
    ap.add_argument('--table', action='store_true')
    ap.add_argument('--list', action='store_true')
    ap.add_argument('--pictures', action='store_true', help='fabric.png, homogeneity.png from the target runs')
    ap.add_argument('--columns', action='store_true', help='columns.md: the 10-slice SD against grains per slice '
                    'within each target run (its window cut into columns; needs the snapshots in --work)')
    ap.add_argument('--work', default=WORK, help='the folder of the snapshots --columns reads (default %(default)s)')
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    if a.job:
        run_job(a.job, a.out)
        return 0
    for name in ('side', 'height'):
        v = getattr(a, name)
        if v is not None and not v > 0:
            ap.error('--%s must be > 0 [mm], got %g' % (name, v))
    side = SIDE if a.side is None else round(a.side * 1e-3, 9)
    height = HEIGHT if a.height is None else round(a.height * 1e-3, 9)
    jobs = [sized(j, side, height) for j in all_jobs()]
    if a.list:
        for j in jobs:
            print('%-24s %s' % (j, 'done' if os.path.exists(os.path.join(a.out, j + '.json')) else '-'))
        return 0
    if a.run:
        if a.run == 'all':
            sel = jobs
        elif a.run == 'index':
            sel = [j for j in jobs if not j.startswith('target')]
        elif a.run == 'target':
            sel = [j for j in jobs if j.startswith('target')]
        else:
            sel = [j if '-box' in j else sized(j, side, height) for j in a.run.split(',')]
            for j in sel:
                parse(j)
        if not 1 <= a.jobs <= 2:
            ap.error('-j must be 1 or 2 (two cores, shared)')
        failed = run_batch(sel, a.out, a.jobs)
        if failed:
            print('FAILED: %s (see %s/<job>.log)' % (', '.join(failed), WORK))
            return 1
    if a.table:
        tables(a.out)
    if a.pictures:
        pictures(a.out)
    if a.columns:
        columns(a.out, a.work)
    return 0


if __name__ == '__main__':
    sys.exit(main())
