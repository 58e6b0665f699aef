# One scout (paper Fig. 4): a stationary e-puck with a virtual head.  Its visual field
# filters the world (VisualFilter), the AttentiveTracker learns where the guards come back,
# EpistemicAction chooses where to look, RobotHead turns there.  World frame, metres.
# Instantiated once per scout by multi_agent.yaml with its row in the simulator:
#   scout1: {graph: scout.yaml, params: {index: 2, heading: 1.57}}
description: a scout - visual filter, attentive tracker, epistemic action, robot head
params:
  index: 2                 # the scout's row in the simulator's poses
  heading: 1.5708          # initial head direction, rad (world frame: pi/2 looks up, +y)
  targets: [0, 1]          # the guards' rows in the simulator's poses
modules:
  visual_filter:     {class: VisualFilter, params: {self_index: "${index}", targets: "${targets}", fov: 60}}
  attentive_tracker:
    class: AttentiveTracker
    params: {matching_radius: 0.15, alpha: 0.97, fallback: last_seen, center: [0.0, 0.0]}
  epistemic_action:  {class: EpistemicAction, params: {self_index: "${index}"}}
  head:              {class: RobotHead, params: {initial_direction: "${heading}"}}
  error:             {class: PredictionError, params: {targets: "${targets}"}}
connections:
  - {from: visual_filter.positions, to: attentive_tracker.positions}
  - {from: visual_filter.certainties, to: attentive_tracker.certainties}
  # censored trials: the tracker asks whether a due reappearance's place is in view (watch), the
  # filter answers on the next tick (observable); an outcome not looked at is no failed trial
  - {from: attentive_tracker.watch, to: visual_filter.places, delay: 1}
  - {from: visual_filter.observable, to: attentive_tracker.observable}
  - {from: attentive_tracker.attention, to: epistemic_action.attention}
  - {from: attentive_tracker.visible, to: epistemic_action.visible}
  - {from: attentive_tracker.certainty, to: epistemic_action.certainty}
  - {from: attentive_tracker.expected_appearance, to: epistemic_action.expected_appearance}
  - {from: attentive_tracker.time_to_appearance, to: epistemic_action.time_to_appearance}
  - {from: attentive_tracker.prediction, to: epistemic_action.prediction}
  - {from: visual_filter.field, to: epistemic_action.field}        # the field's width, for lean and search
  - {from: epistemic_action.target_direction, to: head.target_direction}
  - {from: head.direction, to: epistemic_action.head, delay: 1}
  - {from: head.direction, to: visual_filter.heading, delay: 1}     # the head turns, then the scout sees
  - {from: attentive_tracker.prediction, to: error.prediction}
