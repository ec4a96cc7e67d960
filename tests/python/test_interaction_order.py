"""InteractionSorter: the interaction container kept in spatial order, the same contacts."""
import math

import numpy as np
import pytest
import ellipack
from yade.wrapper import InteractionSorter

from support import falling_pile

mm = 1e-3


def _sorter(O):
    return next(e for e in O.engines if isinstance(e, InteractionSorter))


def _without_sorter(O):
    O.engines = [e for e in O.engines if not isinstance(e, InteractionSorter)]


def _midpoints(O):
    """Midpoints of the bodies' centres of every interaction (candidates too), in the
    container's order."""
    out = []
    for i in O.interactions.all():
        p1, p2 = O.bodies[i.id1].state.pos, O.bodies[i.id2].state.pos
        out.append([(p1[k] + p2[k]) / 2 for k in range(3)])
    return np.array(out)


def _step_gap(m):
    """Median distance between the midpoints of consecutive interactions [m]."""
    return float(np.median(np.linalg.norm(np.diff(m, axis=0), axis=1)))


def test_engines_put_the_sorter_after_the_collider(O):
    falling_pile(O)
    names = [e.__class__.__name__ for e in O.engines]
    k = names.index('InsertionSortCollider')
    assert names[k + 1] == 'InteractionSorter' and names[k + 2] == 'InteractionLoop'
    assert O.engines[k + 1].label == 'interactionSorter'
    # off by default (doc/scale.md §3: it pays only with threads at ~10^4 grains)
    assert not [e for e in ellipack.engines(O) if isinstance(e, InteractionSorter)]
    with pytest.raises(ValueError, match='sortInteractions'):
        ellipack.engines(O, sortInteractions=1)


def test_add_interaction_sorter_to_a_running_scene(O):
    falling_pile(O)
    _without_sorter(O)
    before = [e.__class__.__name__ for e in O.engines]
    s = ellipack.addInteractionSorter(O, order='memory')
    names = [e.__class__.__name__ for e in O.engines]
    k = names.index('InsertionSortCollider')
    # right after the collider, everything else as it was
    assert names[k + 1] == 'InteractionSorter' and names[:k + 1] + names[k + 2:] == before
    assert O.engines[k + 1] is s and s.order == 'memory'
    # a second call finds it: no second sorter, its order set again
    assert ellipack.addInteractionSorter(O) is s and s.order == 'space'
    assert [e.__class__.__name__ for e in O.engines].count('InteractionSorter') == 1
    for _ in range(20):
        O.step()
    assert s.nSorted >= 1
    with pytest.raises(ValueError, match="'space' or 'memory'"):
        ellipack.addInteractionSorter(O, order='spatial')
    assert s.order == 'space'
    O.engines = [e for e in O.engines if e.__class__.__name__ != 'InsertionSortCollider']
    with pytest.raises(ValueError, match='exactly one InsertionSortCollider'):
        ellipack.addInteractionSorter(O)


def test_container_is_in_spatial_order_and_stays_consistent(O):
    falling_pile(O)
    for _ in range(3000):                      # falling, colliding: the container churns
        O.step()
    sorter = _sorter(O)
    assert sorter.nSorted > 3
    # the interactions were last sorted at most a collider period ago: consecutive ones
    # are neighbours, against a box's width for the same interactions in a random order
    m = _midpoints(O)
    assert len(m) > 300
    rng = np.random.default_rng(1)
    gap, gap_random = _step_gap(m), _step_gap(m[rng.permutation(len(m))])
    assert gap < 0.25 * gap_random, (gap, gap_random)
    _check_consistent(O)
    # erasing bodies erases their interactions through Interaction.linIx: each sorted
    # interaction must know its new slot, or another one is removed in its place
    pairs = {(i.id1, i.id2) for i in O.interactions.all()}
    gone = [b.id for b in O.bodies if b.dynamic][::17]
    for k in gone:
        O.bodies.erase(k)
    assert {(i.id1, i.id2) for i in O.interactions.all()} == {p for p in pairs if not set(p) & set(gone)}
    _check_consistent(O)
    for _ in range(300):
        O.step()
    _check_consistent(O)
    assert all(math.isfinite(b.state.pos[2]) for b in O.bodies if b is not None)


def _check_consistent(O):
    """The container's list and the bodies' maps hold the same interactions once each:
    what InteractionContainer keeps in sync through Interaction.linIx (a stale linIx makes
    the collider's erasures remove the wrong slot)."""
    key = lambda i: (min(i.id1, i.id2), max(i.id1, i.id2))
    listed = [key(i) for i in O.interactions.all()]
    assert len(set(listed)) == len(listed)
    for a, b in listed:                         # found through the bodies' maps
        assert O.interactions.has(a, b)
    # Body.intrs() lists a body's real interactions from its map
    mapped = {key(i) for b in O.bodies if b is not None for i in b.intrs()}
    assert mapped == {key(i) for i in O.interactions.all() if i.isReal}


def test_sorting_changes_no_contact(O, tmp_path):
    # From the same saved state, one step with and one without the sorter: the sorter did
    # reorder the container, and the contacts are the same. The step's contact forces come
    # from the same positions, so they are identical; the grains' new positions differ by
    # the round-off of summing the forces in another order at most.
    falling_pile(O)
    _without_sorter(O)
    for _ in range(3500):                      # the collider's order, not sorted
        O.step()
    state = str(tmp_path / 'state.yade.gz')
    O.save(state)
    runs = {}
    for sort in (False, True):
        O.load(state)
        if sort:
            ellipack.addInteractionSorter(O)
        O.step()
        contacts = {(min(i.id1, i.id2), max(i.id1, i.id2)): (i.phys.normalForce.norm(), i.geom.penetrationDepth)
                    for i in O.interactions if i.isReal}
        runs[sort] = {'order': [(i.id1, i.id2) for i in O.interactions.all()], 'contacts': contacts,
                      'pos': np.array([tuple(b.state.pos) for b in O.bodies]),
                      'sorted': _sorter(O).nSorted if sort else 0}
    assert runs[True]['sorted'] == 1
    assert runs[True]['order'] != runs[False]['order']
    assert sorted(runs[True]['order']) == sorted(runs[False]['order'])
    c0, c1 = runs[False]['contacts'], runs[True]['contacts']
    assert len(c0) > 100 and c0.keys() == c1.keys()
    assert all(c0[k] == c1[k] for k in c0)
    d = np.abs(runs[True]['pos'] - runs[False]['pos']).max()
    assert d < 1e-15, d


def test_sorted_run_is_reproducible_and_reloads(O, tmp_path):
    falling_pile(O)
    for _ in range(300):
        O.step()
    state = str(tmp_path / 'state.yade.gz')
    O.save(state)
    runs = []
    for _ in range(2):
        O.load(state)
        for _ in range(600):
            O.step()
        runs.append((np.array([tuple(b.state.pos) + tuple(b.state.ori) for b in O.bodies]),
                     [(i.id1, i.id2) for i in O.interactions.all()], _sorter(O).nSorted))
    assert np.array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1] and runs[0][2] == runs[1][2] > 0
    # the saved scene keeps the container's order (of the interactions YADE saves: those
    # with a geom) and the counter
    again = str(tmp_path / 'again.yade.gz')
    O.save(again)
    O.load(again)
    reloaded = [(i.id1, i.id2) for i in O.interactions.all()]
    assert len(reloaded) > 50
    assert reloaded == [p for p in runs[1][1] if p in set(reloaded)]
    assert _sorter(O).nSorted == runs[1][2]


def test_bad_order_raises(O):
    with pytest.raises(ValueError, match="'space' or 'memory'"):
        InteractionSorter(order='spatial')
    s = InteractionSorter()
    with pytest.raises(ValueError, match='got .random.'):
        s.order = 'random'
