"""VantagePoint on a small synthetic scene: a scout below a short wall remembers a target that it
saw off to the right and then had to predict behind the wall; after settle_ticks it picks a
candidate from which the hidden place is in line of sight (clear of the wall by sight_margin),
within max_travel of its start, and sends the scout there only with move on.  World metres."""
import math

import numpy as np
import pytest

from ikaros_py.errors import GraphError
from ikaros_py.modules.geometry import sight_blocked
from ikaros_py.modules.robots.vantage_point import VantagePoint
from ikaros_py.testing import ModuleHarness

START = (0.0, -0.5)
WALL = [-0.15, 0.0, 0.15, 0.1]
SEEN, HIDDEN = (0.9, 0.5), (0.0, 0.6)        # where the target was seen, and predicted while hidden
POSES = np.array([[0.5, -0.9, 0.0], [START[0], START[1], 1.57]])   # row 0 the target, row 1 the scout


def harness(**params):
    base = dict(self_index=1, targets=[0], obstacles=[WALL], settle_ticks=60, sample_every=1,
                max_travel=0.4, spacing=0.1)
    base.update(params)
    return ModuleHarness(VantagePoint, params=base, inputs={"poses": POSES, "prediction": np.zeros((1, 2)),
                                                            "visible": np.zeros(1)})


def play(h, ticks=61, hidden=HIDDEN, first=0):
    """Tick 0-4: the target not yet seen (its prediction a made-up centre); 5-14 seen at SEEN;
    then hidden, predicted at ``hidden``."""
    for t in range(first, first + ticks):
        if t < 5:
            pred, vis = (-0.9, -0.9), 0.0
        elif t < 15:
            pred, vis = SEEN, 1.0
        else:
            pred, vis = hidden, 0.0
        h.step(poses=POSES, prediction=np.array([pred]), visible=np.array([vis]))


def test_it_picks_a_candidate_that_sees_the_occluded_place_and_drives_there():
    h = harness(move=True)
    play(h, ticks=60)
    assert np.isnan(h["goal"]).all() and np.isnan(h["best"]).all()        # before the decision
    assert h["samples"][0] == 10 + 45                                      # never-seen ticks not remembered
    play(h, ticks=1, first=60)
    best = h["best"]
    wall = [(WALL[0] - 0.02, WALL[1] - 0.02, WALL[2] + 0.02, WALL[3] + 0.02)]
    assert sight_blocked(*START, *HIDDEN, wall)                            # the start does not see it
    assert not sight_blocked(*best, *HIDDEN, wall)                         # the choice does
    assert not sight_blocked(*best, *SEEN, wall)                           # and keeps what it saw
    assert math.dist(best, START) <= 0.4 + 1e-9
    assert np.array_equal(h["goal"], best)
    assert np.isclose(h["gain"][0], 46 / 56)                               # every hidden place gained
    # the scores: 10 of the 56 places from the start, NaN outside max_travel
    k = int(np.argmin(np.linalg.norm(h["candidates"] - START, axis=1)))
    assert np.isclose(h["scores"][k], 10 / 56)
    far = np.linalg.norm(h["candidates"] - START, axis=1) > 0.4 + 1e-9
    assert np.isnan(h["scores"][far]).all() and not np.isnan(h["scores"][~far]).all()
    goal = h["goal"].copy()
    play(h, ticks=100, hidden=(0.9, 0.9), first=61)                        # decided once, held
    assert np.array_equal(h["goal"], goal)


def test_move_false_keeps_the_scout_still_but_reports_the_choice():
    moving, still = harness(move=True), harness()
    play(moving)
    play(still)
    assert np.isnan(still["goal"]).all()
    assert np.array_equal(still["best"], moving["best"])


def test_with_nothing_behind_an_occluder_it_stays():
    h = harness(move=True)
    play(h, hidden=(0.0, -0.1))                # predicted in plain view of the start
    assert np.isnan(h["goal"]).all() and np.array_equal(h["best"], START) and h["gain"][0] == 0.0


def test_the_sight_margin_is_what_keeps_edge_places_from_favouring_the_start():
    # a place on the very edge of the start's view (the sight line grazes the wall's corner), as a
    # place where a target vanished is: in exact line of sight from the start only
    edge = (0.15 * 1.1 / 0.5 + 0.003, 0.6)
    assert not sight_blocked(*START, *edge, [tuple(WALL)])
    exact, margin = harness(move=True, sight_margin=0.0), harness(move=True)
    play(exact, hidden=edge)
    play(margin, hidden=edge)
    assert np.isnan(exact["goal"]).all()                      # exact: the start looks best
    assert not np.isnan(margin["goal"]).all()                 # with the margin it moves to see it clearly


def test_candidates_keep_clear_of_the_targets_places_and_of_obstacles():
    h = harness(move=True, clearance=0.12, body_radius=0.12)
    play(h)
    cand, scores = h["candidates"], h["scores"]
    ok = ~np.isnan(scores)
    for x, y in cand[ok]:
        assert math.dist((x, y), HIDDEN) >= 0.12 and math.dist((x, y), SEEN) >= 0.12
        assert not (WALL[0] - 0.12 < x < WALL[2] + 0.12 and WALL[1] - 0.12 < y < WALL[3] + 0.12)
    # a candidate 0.1 m below the wall is in reach, but a body of radius 0.12 there would overlap it
    k = int(np.argmin(np.linalg.norm(cand - (0.0, -0.1), axis=1)))
    assert np.isnan(scores[k])


def test_inputs_that_disagree_are_a_graph_error():
    with pytest.raises(GraphError, match="visible"):
        ModuleHarness(VantagePoint, params={"self_index": 1},
                      inputs={"poses": POSES, "prediction": np.zeros((2, 2)), "visible": np.zeros(1)})
