"""EpistemicAction (paper section 3.1): where a scout's head looks, mode by mode.

World frame, metres; directions in radians in (-pi, pi]; times in ticks.  The scout
under test is robot 1 of three, at (1, 1); dt = 0.1 s, so the default scan_speed of
0.8 rad/s is 0.08 rad per tick (home, scan_width, lean_margin: degrees).
"""
import math

import numpy as np
import pytest

from ikaros_py import Runtime, check_module_class, load_graph
from ikaros_py.errors import GraphError
from ikaros_py.modules.attention import epistemic_action
from ikaros_py.modules.attention.epistemic_action import EpistemicAction, LeftTarget, Mode, field_width
from ikaros_py.modules.geometry import wrap_angle_scalar as wrap_angle
from ikaros_py.testing import ModuleHarness

DT = 0.1
SCOUT = (1.0, 1.0)
POSES = np.array([[5.0, 5.0, 0.0], [SCOUT[0], SCOUT[1], 0.3], [-2.0, 0.0, 1.0]])
TRACK, ANTICIPATE, LINGER, EXPLORE = 0, 1, 2, 3


def harness(n=1, head=False, **params):
    params.setdefault("self_index", 1)
    inputs = {"poses": POSES, "attention": np.zeros(2), "visible": np.zeros(n), "certainty": np.zeros(n),
              "expected_appearance": np.zeros((n, 2)), "time_to_appearance": np.full(n, -1.0)}
    if head:
        inputs["head"] = np.zeros(1)
    return ModuleHarness(EpistemicAction, params=params, inputs=inputs, tick_duration=DT)


def toward(x, y):
    return math.atan2(y - SCOUT[1], x - SCOUT[0])


def state(h):
    return int(h["mode"][0]), float(h["target_direction"][0])


def test_class_passes_the_checker_and_documents_everything():
    assert check_module_class(EpistemicAction) == []
    assert EpistemicAction.__doc__.strip()
    for decl in [*EpistemicAction.parameters.values(), *EpistemicAction.inputs.values(),
                 *EpistemicAction.outputs.values()]:
        assert decl.doc


def test_wrap_angle_range():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-0.25) == -0.25


def test_track_looks_at_the_attention_point():
    h = harness(n=2)
    h.step(visible=[0.0, 1.0], attention=[3.0, 4.0], time_to_appearance=[5.0, -1.0], certainty=[0.9, 1.0])
    assert state(h) == (TRACK, math.atan2(3.0, 2.0))
    h.step(attention=[-1.0, 1.0])                    # straight to the left: pi, not -pi
    assert state(h) == (TRACK, math.pi)


def test_anticipate_when_certain_looks_at_the_expected_appearance():
    h = harness(certainty_threshold=0.5)
    h.step(visible=[0.0], certainty=[0.8], time_to_appearance=[30.0],
           expected_appearance=[[-1.0, 2.0]], attention=[9.0, 9.0])
    assert state(h) == (ANTICIPATE, toward(-1.0, 2.0))


def test_anticipate_when_due_within_lead_even_with_low_certainty():
    h = harness(lead=10)
    h.step(certainty=[0.01], time_to_appearance=[10.0], expected_appearance=[[1.0, -3.0]])
    assert state(h) == (ANTICIPATE, toward(1.0, -3.0))
    assert h["target_direction"][0] == -math.pi / 2


def test_anticipate_picks_the_soonest_qualifying_target():
    h = harness(n=3, lead=10, certainty_threshold=0.5)
    # target 0 is due soonest but neither certain nor within lead; target 2 is certain but later
    # than target 1, which is also certain
    h.step(certainty=[0.1, 0.9, 0.95], time_to_appearance=[40.0, 60.0, 70.0],
           expected_appearance=[[5.0, 1.0], [1.0, 5.0], [-5.0, 1.0]])
    assert state(h) == (ANTICIPATE, math.pi / 2)
    # ties in time: the more certain one
    h.step(certainty=[0.1, 0.6, 0.9], time_to_appearance=[40.0, 60.0, 60.0])
    assert state(h) == (ANTICIPATE, math.pi)
    # ties in time and certainty: the first
    h.step(certainty=[0.1, 0.9, 0.9], time_to_appearance=[40.0, 60.0, 60.0])
    assert state(h) == (ANTICIPATE, math.pi / 2)
    # a NaN certainty (here of one due within lead) counts as -1 against a tie
    h.step(certainty=[math.nan, 0.2, 0.9], time_to_appearance=[5.0, 5.0, 60.0])
    assert state(h) == (ANTICIPATE, math.pi / 2)
    # a visible target's numbers are ignored: target 1 is visible -> track
    h.step(visible=[0.0, 1.0, 0.0], attention=[2.0, 2.0])
    assert state(h) == (TRACK, math.pi / 4)


def test_linger_at_the_disappearance_place_then_explore():
    h = harness(linger=5)
    h.step(visible=[1.0], attention=[4.0, 1.0])                 # tracking, straight right
    assert state(h) == (TRACK, 0.0)
    h.step(visible=[1.0], attention=[1.0, 4.0])                 # last seen straight up
    lost = math.pi / 2
    modes = []
    for _ in range(5):
        # the tracker's attention moves elsewhere (its centre fallback): the place is kept
        h.step(visible=[0.0], attention=[-7.0, -7.0], certainty=[0.3], time_to_appearance=[-1.0])
        modes.append(state(h))
    assert modes == [(LINGER, lost)] * 5
    h.step()
    assert h["mode"][0] == EXPLORE
    assert h["target_direction"][0] == pytest.approx(lost + 0.08)   # explores on from where it looked


def test_linger_zero_explores_at_once():
    h = harness(linger=0)
    h.step(visible=[1.0], attention=[1.0, 4.0])
    h.step(visible=[0.0])
    assert h["mode"][0] == EXPLORE


def test_never_seen_explores_from_home_which_defaults_to_the_body_heading():
    h = harness()
    assert h["target_direction"][0] == 0.0                  # before the first tick the poses are unknown
    h.step()
    assert state(h) == (EXPLORE, pytest.approx(0.3 + 0.08))  # poses[1, 2] = 0.3
    h = harness(home=math.degrees(-2.0))
    h.step()
    assert state(h) == (EXPLORE, pytest.approx(-2.0 + 0.08))


def test_modes_are_an_enum_with_the_output_numbers_and_the_old_names():
    assert [int(m) for m in Mode] == [0, 1, 2, 3, 4, 5]
    assert [m.name for m in Mode] == ["TRACK", "ANTICIPATE", "LINGER", "EXPLORE", "SEARCH", "RETURN"]
    for m in Mode:
        assert getattr(epistemic_action, m.name) is m and m.name in epistemic_action.__all__
    h = harness()
    h.step()
    assert Mode(int(h["mode"][0])) is Mode.EXPLORE


def test_home_is_in_degrees():
    h = harness(home=90.0, scan_speed=0.0)
    h.step()
    assert h["target_direction"][0] == pytest.approx(math.pi / 2)
    assert EpistemicAction.parameters["home"].unit == "deg"


def test_the_left_target_returns_along_its_velocity_and_is_forgotten():
    left = LeftTarget()
    assert left.place([False], 30) is None                   # nothing left
    left.leave(0, 1, 1.0, 2.0, 0.1, -0.2)
    for _ in range(3):
        left.age()
    assert left.place([False], 30) == pytest.approx((1.3, 1.4))
    assert left.place([False], 2) is None and left.target == left.due == -1   # too long ago: forgotten
    left.leave(0, 1, 1.0, 2.0, 0.1, -0.2)
    assert left.place([True], 30) is None and left.target == -1             # seen again: forgotten


def test_parameters_with_a_unit_declare_it():
    units = {n: p.unit for n, p in EpistemicAction.parameters.items()}
    assert units == {"self_index": None, "rules": None, "certainty_threshold": None, "lead": "ticks", "linger": "ticks",
                     "scan_speed": "rad/s", "scan_width": "deg", "home": "deg", "linger_unassociated": None,
                     "lean": None, "lean_margin": "deg", "leave": None, "return_ticks": "ticks", "search": None,
                     "min_distance": "m"}


def test_home_is_zero_with_positions_only():
    inputs = {"poses": POSES[:, :2].copy(), "attention": np.zeros(2), "visible": np.zeros(1),
              "certainty": np.zeros(1), "expected_appearance": np.zeros((1, 2)),
              "time_to_appearance": np.full(1, -1.0)}
    h = ModuleHarness(EpistemicAction, params={"self_index": 1}, inputs=inputs, tick_duration=DT)
    h.step()
    assert state(h) == (EXPLORE, pytest.approx(0.08))


def test_lead_switches_explore_to_anticipate_at_exactly_lead():
    h = harness(lead=10, linger=0, certainty_threshold=0.5)
    modes = {}
    for tta in range(20, 4, -1):
        h.step(certainty=[0.05], time_to_appearance=[float(tta)], expected_appearance=[[1.0, -2.0]])
        modes[tta] = state(h)
    assert all(modes[t][0] == EXPLORE for t in range(20, 10, -1))
    assert all(modes[t] == (ANTICIPATE, -math.pi / 2) for t in range(10, 4, -1))


def test_due_target_overrides_lingering():
    h = harness(lead=10, linger=50, linger_unassociated=False)
    h.step(visible=[1.0], attention=[4.0, 1.0])
    h.step(visible=[0.0], certainty=[0.1], time_to_appearance=[20.0], expected_appearance=[[1.0, 3.0]])
    assert h["mode"][0] == LINGER                           # not due, not certain: linger
    h.step(time_to_appearance=[10.0])
    assert state(h) == (ANTICIPATE, math.pi / 2)
    h.step(time_to_appearance=[-1.0])                       # expectation dropped, still recent
    assert state(h) == (LINGER, 0.0)


def test_full_turn_sweeps_at_scan_speed_and_wraps():
    h = harness(scan_speed=0.8, home=math.degrees(3.0))
    dirs = []
    for _ in range(30):
        h.step()
        dirs.append(h["target_direction"][0])
    dirs = np.array(dirs)
    assert np.all(dirs <= math.pi) and np.all(dirs > -math.pi)
    steps = np.array([wrap_angle(b - a) for a, b in zip(dirs[:-1], dirs[1:])])
    np.testing.assert_allclose(steps, 0.8 * DT, atol=1e-12)
    assert dirs[0] == pytest.approx(3.0 + 0.08)
    assert np.any(dirs < 0)                                 # passed pi and came out at -pi
    np.testing.assert_allclose(dirs, [wrap_angle(3.0 + 0.08 * k) for k in range(1, 31)], atol=1e-12)


def test_negative_scan_speed_turns_clockwise():
    h = harness(scan_speed=-0.5, home=0.0)
    h.step().step()
    assert h["target_direction"][0] == pytest.approx(-0.1)


def test_explore_starts_from_the_head_direction():
    h = harness(head=True, linger=0)
    h.step(head=[2.5])                  # tick 0: a delayed head reads 0, so the start is home (0.3)
    assert state(h) == (EXPLORE, pytest.approx(0.3 + 0.08))
    h.step(visible=[1.0], attention=[2.0, 1.0])
    assert state(h) == (TRACK, 0.0)
    h.step(visible=[0.0], head=[2.5])                       # from tick 1 on the head is believed
    assert state(h) == (EXPLORE, pytest.approx(2.5 + 0.08))
    h.step(head=[-1.0])                                     # the head input only sets the start
    assert h["target_direction"][0] == pytest.approx(2.5 + 0.16)
    h = harness(head=True)
    h.step(visible=[1.0], attention=[2.0, 1.0])
    h.step(visible=[0.0], head=[-1.0])                      # linger 20 ticks first
    for _ in range(20):
        h.step()
    assert state(h) == (EXPLORE, pytest.approx(-1.0 + 0.08))


def test_back_and_forth_sweep_stays_in_the_arc_and_reverses():
    width = 90.0
    half = math.radians(width) / 2
    h = harness(scan_width=width, home=180.0, scan_speed=0.8, head=True, linger=0)
    h.step(visible=[1.0], attention=[2.0, 1.0])              # tick 0 tracks, so exploring reads the head
    dirs = []
    for _ in range(120):
        h.step(visible=[0.0], head=[3.0])                                   # start at pi - 0.1416 (inside the arc)
        dirs.append(h["target_direction"][0])
    offsets = np.array([wrap_angle(d - math.pi) for d in dirs])
    assert np.all(np.abs(offsets) <= half + 1e-12)
    assert offsets[0] == pytest.approx(wrap_angle(3.0 - math.pi) + 0.08)
    steps = np.diff(offsets)
    # constant speed, except at the ticks where it turns around at an end of the arc
    regular = np.abs(np.abs(steps) - 0.08) < 1e-9
    assert regular.mean() > 0.9
    assert np.any(steps > 0) and np.any(steps < 0)
    assert offsets.max() == pytest.approx(half, abs=0.08) and offsets.min() == pytest.approx(-half, abs=0.08)


def test_back_and_forth_clips_a_start_outside_the_arc():
    h = harness(scan_width=60.0, home=0.0, head=True, linger=0)
    h.step(visible=[1.0], attention=[2.0, 1.0])
    h.step(visible=[0.0], head=[2.0])
    assert h["target_direction"][0] == pytest.approx(math.radians(30.0) - 0.08)  # from the upper end, turning back


def test_point_at_the_scout_holds_the_direction():
    h = harness()
    h.step(visible=[1.0], attention=[1.0, 3.0])
    assert state(h) == (TRACK, math.pi / 2)
    h.step(attention=list(SCOUT))
    assert state(h) == (TRACK, math.pi / 2)
    h.step(attention=[SCOUT[0] + 1e-5, SCOUT[1]])            # within min_distance
    assert state(h) == (TRACK, math.pi / 2)
    h.step(attention=[np.nan, 2.0])                          # nonsense holds too
    assert state(h) == (TRACK, math.pi / 2)


def test_own_pose_row_is_used():
    h = harness(self_index=2)                                # robot 2 at (-2, 0)
    h.step(visible=[1.0], attention=[-2.0, 5.0])
    assert state(h) == (TRACK, math.pi / 2)


@pytest.mark.parametrize("index", [3, -1])
def test_bad_self_index_is_a_graph_error(index):
    with pytest.raises(GraphError, match=r"self_index.*3 rows"):
        harness(self_index=index)


def test_targets_must_agree():
    inputs = {"poses": POSES, "attention": np.zeros(2), "visible": np.zeros(2), "certainty": np.zeros(2),
              "expected_appearance": np.zeros((2, 2)), "time_to_appearance": np.zeros(3)}
    with pytest.raises(GraphError, match=r"time_to_appearance.*\(3,\).*2 targets"):
        ModuleHarness(EpistemicAction, params={"self_index": 0}, inputs=inputs)


def test_wired_to_a_real_attentive_tracker_in_a_graph(write):
    """Port names agree with AttentiveTracker's outputs; head fed back with delay 1 (a perfect head)."""
    write("plug.py", '''
from ikaros_py.modules.attention.epistemic_action import EpistemicAction as _E


class EpistemicAction(_E):
    """EpistemicAction (the built-in class, registered here until the catalog lists it)."""
''')
    g = write("g.yaml", """
        tick_duration: 0.1
        plugins: [plug.py]
        modules:
          poses:   {class: Constant, params: {value: [[1.0, 1.0, 0.0], [0.0, 0.0, 0.0]]}}
          targets: {class: Constant, params: {value: [[1.0, 3.0], [4.0, 4.0]]}}
          seen:    {class: Constant, params: {value: [1.0, 0.0]}}
          tracker: {class: AttentiveTracker, params: {center: [0.0, 0.0], matching_radius: 0.1}}
          ea:      {class: EpistemicAction, params: {self_index: 0}}
        connections:
          - {from: targets.y, to: tracker.positions}
          - {from: seen.y, to: tracker.certainties}
          - {from: poses.y, to: ea.poses}
          - {from: tracker.attention, to: ea.attention}
          - {from: tracker.visible, to: ea.visible}
          - {from: tracker.certainty, to: ea.certainty}
          - {from: tracker.expected_appearance, to: ea.expected_appearance}
          - {from: tracker.time_to_appearance, to: ea.time_to_appearance}
          - {from: ea.target_direction, to: ea.head, delay: 1}
    """)
    rt = Runtime(load_graph(g))
    rt.step()
    assert rt["ea.mode"][0] == TRACK and rt["ea.target_direction"][0] == math.pi / 2   # target 0 at (1, 3)
    rt.close()


# -- beyond the paper: lean while tracking, search around the prediction -------------------------

SEARCH = 4


def field(fov_deg, heading=0.0, reach=3.0):
    """VisualFilter.field for a scout at SCOUT: [apex, left corner, right corner]."""
    half = math.radians(fov_deg) / 2
    return np.array([SCOUT, [SCOUT[0] + reach * math.cos(heading + half), SCOUT[1] + reach * math.sin(heading + half)],
                     [SCOUT[0] + reach * math.cos(heading - half), SCOUT[1] + reach * math.sin(heading - half)]])


def full_harness(n=2, fov=60.0, **params):
    params.setdefault("self_index", 1)
    inputs = {"poses": POSES, "attention": np.zeros(2), "visible": np.zeros(n), "certainty": np.zeros(n),
              "expected_appearance": np.zeros((n, 2)), "time_to_appearance": np.full(n, -1.0),
              "prediction": np.zeros((n, 2)), "field": field(fov)}
    return ModuleHarness(EpistemicAction, params=params, inputs=inputs, tick_duration=DT)


def at(deg, r=2.0):
    """The point at distance r from the scout in direction deg."""
    return [SCOUT[0] + r * math.cos(math.radians(deg)), SCOUT[1] + r * math.sin(math.radians(deg))]


@pytest.mark.parametrize("fov", [10.0, 30.0, 60.0, 179.0, 180.0, 270.0, 359.0, 360.0])
def test_field_width_is_read_from_the_visual_filters_corners(fov):
    for heading in (0.0, 2.0, -3.0):
        assert math.degrees(field_width(field(fov, heading))) == pytest.approx(fov, abs=1e-9)


def test_field_width_agrees_with_a_real_visual_filter():
    from ikaros_py.modules.robots.visual_filter import VisualFilter
    for fov in (30.0, 120.0, 360.0):
        h = ModuleHarness(VisualFilter, params={"self_index": 1, "fov": fov, "targets": [0]},
                          inputs={"poses": POSES, "heading": np.array([0.7])})
        h.step()
        assert math.degrees(field_width(h["field"])) == pytest.approx(fov, abs=1e-9)


def test_lean_turns_toward_a_due_reappearance_as_far_as_the_tracked_target_stays_in_view():
    h = full_harness(fov=60.0, lean_margin=5.0, lead=10, leave=False)
    seen = dict(visible=[1.0, 0.0], attention=at(0.0), prediction=[at(0.0), at(80.0)],
                time_to_appearance=[-1.0, 5.0], expected_appearance=[at(0.0), at(60.0)])
    h.step(**seen)
    assert state(h) == (TRACK, pytest.approx(math.radians(25.0)))     # fov/2 - margin
    h.step(expected_appearance=[at(0.0), at(-12.0)])                   # within reach: straight at it
    assert state(h) == (TRACK, pytest.approx(math.radians(-12.0)))
    # not due yet: toward the hidden target's prediction instead (80 degrees: as far as it can)
    h.step(time_to_appearance=[-1.0, 50.0])
    assert state(h) == (TRACK, pytest.approx(math.radians(25.0)))
    h.step(prediction=[at(0.0), at(-20.0)])
    assert state(h) == (TRACK, pytest.approx(math.radians(-20.0)))


RETURN = 5


def test_leave_glances_at_a_due_reappearance_that_does_not_fit_then_returns_to_the_tracked_target():
    h = full_harness(fov=60.0, lean_margin=5.0, lead=10, return_ticks=30)
    # target 0 tracked, moving -1 degree per tick at r = 2; target 1 due at 70 degrees
    h.step(visible=[1.0, 0.0], attention=at(0.0), prediction=[at(0.0), at(80.0)],
           time_to_appearance=[-1.0, 50.0], expected_appearance=[at(0.0), at(70.0)])
    assert h["mode"][0] == TRACK
    h.step(attention=at(-1.0), prediction=[at(-1.0), at(80.0)], time_to_appearance=[-1.0, 5.0])
    # 71 degrees apart > 60 - 2 x 5: the reappearance 5 degrees inside the field's far edge
    assert state(h) == (ANTICIPATE, pytest.approx(math.radians(70.0 - 25.0)))
    h.step(visible=[0.0, 0.0], time_to_appearance=[-1.0, 3.0])        # the tracked one is out of view
    assert state(h) == (ANTICIPATE, pytest.approx(math.radians(70.0)))
    # the reappearance is seen 2 ticks after leaving: back to where target 0 would be now
    left_at, v = np.array(at(-1.0)), np.subtract(at(-1.0), at(0.0))
    h.step(visible=[0.0, 1.0], attention=at(70.0), prediction=[at(-1.0), at(70.0)],
           time_to_appearance=[-1.0, -1.0])
    mode, direction = state(h)
    assert mode == RETURN
    assert direction == pytest.approx(toward(*(left_at + 2 * v)))
    h.step(visible=[1.0, 1.0], attention=at(-5.0), prediction=[at(-5.0), at(70.0)])   # found: track again
    assert h["mode"][0] == TRACK


def test_leave_returns_for_at_most_return_ticks_and_false_keeps_the_tracked_target():
    def glance(**params):
        h = full_harness(fov=60.0, lean_margin=5.0, lead=10, **params)
        h.step(visible=[1.0, 0.0], attention=at(0.0), prediction=[at(0.0), at(80.0)],
               time_to_appearance=[-1.0, 5.0], expected_appearance=[at(0.0), at(90.0)])
        return h
    h = glance(return_ticks=2)
    assert h["mode"][0] == ANTICIPATE
    h.step(visible=[0.0, 1.0], attention=at(90.0), prediction=[at(0.0), at(90.0)], time_to_appearance=[-1.0, -1.0])
    assert h["mode"][0] == RETURN
    h.step()
    h.step()                                                        # 3 ticks: given up, track target 1
    assert h["mode"][0] == TRACK
    h = glance(leave=False)
    assert state(h) == (TRACK, pytest.approx(math.radians(25.0)))


def test_lean_keeps_two_visible_targets_in_view():
    h = full_harness(fov=60.0, lean_margin=5.0)
    h.step(visible=[1.0, 1.0], attention=at(10.0), prediction=[at(10.0), at(40.0)])
    assert state(h) == (TRACK, pytest.approx(math.radians(35.0)))     # both in the field
    h.step(prediction=[at(10.0), at(-10.0)])
    assert state(h) == (TRACK, pytest.approx(math.radians(-10.0)))    # within reach: at it


def test_lean_false_or_no_field_is_the_papers_a_visible_target_wins():
    seen = dict(visible=[1.0, 0.0], attention=at(0.0), prediction=[at(0.0), at(80.0)],
                time_to_appearance=[-1.0, 5.0], expected_appearance=[at(0.0), at(60.0)])
    h = full_harness(lean=False)
    h.step(**seen)
    assert state(h) == (TRACK, pytest.approx(0.0))
    h = harness(n=2)                                                    # no field, no prediction
    h.step(**{k: v for k, v in seen.items() if k != "prediction"})
    assert state(h) == (TRACK, pytest.approx(0.0))


def test_search_sweeps_around_the_hidden_targets_predicted_direction():
    h = full_harness(n=1, fov=30.0, linger=0, certainty_threshold=0.9, lead=10)
    dirs = []
    for k in range(60):                                                 # the prediction moves 0.5 deg/tick
        h.step(visible=[0.0], certainty=[0.2], time_to_appearance=[100.0 - k],
               prediction=[at(90.0 + 0.5 * k)], expected_appearance=[at(150.0)])
        assert h["mode"][0] == SEARCH
        dirs.append(math.degrees(h["target_direction"][0]) - (90.0 + 0.5 * k))
    dirs = np.array(dirs)
    assert dirs.min() >= -15.0 - 1e-9 and dirs.max() <= 15.0 + 1e-9          # +- fov/2 around it
    assert dirs.min() < -10.0 and dirs.max() > 10.0                            # both sides (4.6 deg steps)
    assert np.abs(np.diff(dirs)).max() <= math.degrees(0.08) + 0.5 + 1e-9     # at scan_speed
    # when its expectation is over, the paper's sweep
    h.step(time_to_appearance=[-1.0])
    assert h["mode"][0] == EXPLORE
    # search false: the sweep at once
    h = full_harness(n=1, fov=30.0, linger=0, search=False)
    h.step(visible=[0.0], certainty=[0.2], time_to_appearance=[100.0], prediction=[at(90.0)])
    assert h["mode"][0] == EXPLORE


def test_search_is_not_needed_with_a_field_all_around():
    h = full_harness(n=1, fov=360.0, linger=0, certainty_threshold=0.9)
    h.step(visible=[0.0], certainty=[0.2], time_to_appearance=[100.0], prediction=[at(90.0)])
    assert h["mode"][0] == EXPLORE


def test_linger_only_after_an_unassociated_disappearance():
    """The paper: 'if an unassociated event is triggered the system will focus the attention
    where the target disappeared for a while'; with an expectation it searches at once."""
    h = full_harness(n=1, fov=60.0, linger=20, lead=10)
    h.step(visible=[1.0], attention=at(0.0), prediction=[at(0.0)])
    h.step(visible=[0.0], certainty=[0.9], time_to_appearance=[50.0], prediction=[at(10.0)],
           expected_appearance=[at(90.0)])
    assert h["mode"][0] == SEARCH
    h = full_harness(n=1, fov=60.0, linger=20, lead=10)
    h.step(visible=[1.0], attention=at(0.0), prediction=[at(0.0)])
    h.step(visible=[0.0], certainty=[0.9], time_to_appearance=[-1.0], prediction=[at(0.0)])
    assert state(h) == (LINGER, pytest.approx(0.0))


def test_search_takes_the_hidden_targets_in_turn():
    h = full_harness(n=2, fov=30.0, linger=0, lead=5)
    centres = []
    for k in range(80):
        h.step(visible=[0.0, 0.0], certainty=[0.2, 0.2], time_to_appearance=[100.0 - k, 150.0 - k],
               prediction=[at(90.0), at(-90.0)])
        assert h["mode"][0] == SEARCH
        d = math.degrees(h["target_direction"][0])
        centres.append(90 if abs(d - 90) <= 15 + 1e-9 else (-90 if abs(d + 90) <= 15 + 1e-9 else None))
    assert None not in centres
    assert centres[0] == 90 and -90 in centres and centres[-1] in (90, -90)
    first_switch = centres.index(-90)
    assert 12 <= first_switch <= 15                 # one full sweep (4 x 15 deg at 4.6 deg/tick) first
