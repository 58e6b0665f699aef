"""The built-in modules of ikaros-py (installed as the package ``ikaros_py.modules``).

``CATALOG`` maps each class name to ``"module.path:Class"``; the kernel reads it to
find built-ins and imports a module file only when a graph uses its class.
"""

CATALOG = {
    # basic
    "Constant": "ikaros_py.modules.basic.constant:Constant",
    "Noise": "ikaros_py.modules.basic.noise:Noise",
    "Sum": "ikaros_py.modules.basic.sum:Sum",
    "Scale": "ikaros_py.modules.basic.scale:Scale",
    "Delay": "ikaros_py.modules.basic.delay:Delay",
    "Print": "ikaros_py.modules.basic.print:Print",
    "Counter": "ikaros_py.modules.basic.counter:Counter",
    "RecordingSource": "ikaros_py.modules.basic.recording_source:RecordingSource",
    # vision (paper Fig. 1)
    "TrackScene": "ikaros_py.modules.vision.track_scene:TrackScene",
    "VideoSource": "ikaros_py.modules.vision.video_source:VideoSource",
    "VideoWriter": "ikaros_py.modules.vision.video_writer:VideoWriter",
    "ColorTracker": "ikaros_py.modules.vision.color_tracker:ColorTracker",
    "MotionTracker": "ikaros_py.modules.vision.motion_tracker:MotionTracker",
    # attention (paper section 2.1) and baselines
    "AttentiveTracker": "ikaros_py.modules.attention.attentive_tracker:AttentiveTracker",
    "KalmanTracker": "ikaros_py.modules.attention.kalman_tracker:KalmanTracker",
    "LastSeenTracker": "ikaros_py.modules.attention.last_seen_tracker:LastSeenTracker",
    "EpistemicAction": "ikaros_py.modules.attention.epistemic_action:EpistemicAction",
    # robots (paper section 3)
    "EpuckSim": "ikaros_py.modules.robots.epuck_sim:EpuckSim",
    "VisualFilter": "ikaros_py.modules.robots.visual_filter:VisualFilter",
    "RobotHead": "ikaros_py.modules.robots.robot_head:RobotHead",
    "CooperativeFusion": "ikaros_py.modules.robots.cooperative_fusion:CooperativeFusion",
    "VantagePoint": "ikaros_py.modules.robots.vantage_point:VantagePoint",
    # measuring
    "PredictionError": "ikaros_py.modules.measure.prediction_error:PredictionError",
    # Ikaros 3's standard modules (modules/ikaros/): `class: ikaros.Add` in YAML, class="Add" in an .ikg
    "ikaros.Constant": "ikaros_py.modules.ikaros.constant:Constant",
    "ikaros.Print": "ikaros_py.modules.ikaros.print:Print",
    "ikaros.Add": "ikaros_py.modules.ikaros.combine:Add",
    "ikaros.Subtract": "ikaros_py.modules.ikaros.combine:Subtract",
    "ikaros.Multiply": "ikaros_py.modules.ikaros.combine:Multiply",
    "ikaros.Divide": "ikaros_py.modules.ikaros.combine:Divide",
    "ikaros.Scale": "ikaros_py.modules.ikaros.scale:Scale",
    "ikaros.Sum": "ikaros_py.modules.ikaros.reduce:Sum",
    "ikaros.Average": "ikaros_py.modules.ikaros.reduce:Average",
    "ikaros.Max": "ikaros_py.modules.ikaros.reduce:Max",
    "ikaros.Min": "ikaros_py.modules.ikaros.reduce:Min",
    "ikaros.Integrator": "ikaros_py.modules.ikaros.integrator:Integrator",
    "ikaros.TimeSeries": "ikaros_py.modules.ikaros.time_series:TimeSeries",
    "ikaros.FunctionGenerator": "ikaros_py.modules.ikaros.function_generator:FunctionGenerator",
    "ikaros.Randomizer": "ikaros_py.modules.ikaros.random_source:Randomizer",
    "ikaros.Noise": "ikaros_py.modules.ikaros.random_source:Noise",
    "ikaros.Threshold": "ikaros_py.modules.ikaros.threshold:Threshold",
    "ikaros.Logger": "ikaros_py.modules.ikaros.logger:Logger",
    "ikaros.OutputFile": "ikaros_py.modules.ikaros.output_file:OutputFile",
    "ikaros.InputFile": "ikaros_py.modules.ikaros.input_file:InputFile",
    "ikaros.Module": "ikaros_py.modules.ikaros.empty_module:Module",
}
