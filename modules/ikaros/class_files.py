"""What each Ikaros class file (``Source/Modules/**/NAME.ikc``) declares that Ikaros's check sum
counts: the class's parameters in the file's order, as (name, Ikaros type[, options][, default
text]) -- options for a ``number`` parameter chosen from a menu (counted as the option's index),
the default text for a ``string`` parameter this project keeps as another type (Randomizer's
``size``) or does not have (OutputFile's ``directory``). Read from Ikaros 3 at 660266b; Ikaros's
own component parameters (log_level, module_start, start_tick, async, color) are not counted.
"""

IKC_PARAMETERS = {
    'Add': (),
    'Average': (),
    'Constant': (('data', 'matrix'),),
    'Divide': (),
    'FunctionGenerator': (('type', 'number', ('sine', 'triangle', 'ramp', 'square', 'ticksquare')), ('offset', 'number'), ('amplitude', 'number'), ('frequency', 'number'), ('shift', 'number'), ('duty', 'number'), ('basetime', 'number'), ('tickduty', 'number')),
    'InputFile': (('filename', 'string'), ('format', 'string'), ('delimiter', 'string'), ('header', 'bool'), ('send_end_of_file', 'bool')),
    'Integrator': (('alpha', 'number'), ('beta', 'number'), ('min', 'number'), ('max', 'number')),
    'Logger': (),
    'Max': (),
    'Min': (),
    'Module': (),
    'Multiply': (),
    'Noise': (('type', 'string'), ('min', 'number'), ('max', 'number'), ('mean', 'number'), ('stddev', 'number'), ('seed', 'number')),
    'OutputFile': (('filename', 'string'), ('format', 'string'), ('delimiter', 'string'), ('number_format', 'string'), ('decimals', 'number'), ('timestamp', 'string'), ('existing_file', 'string'), ('start_index', 'number'), ('flush_interval', 'number'), ('header', 'bool'), ('single_trigger', 'bool'), ('directory', 'string', '')),
    'Print': (),
    'Randomizer': (('size', 'string', '2,3'), ('min', 'number'), ('max', 'number'), ('seed', 'number')),
    'Scale': (('factor', 'number'),),
    'Subtract': (),
    'Sum': (),
    'Threshold': (('bypass', 'bool'), ('threshold', 'number'), ('type', 'number', ('binary', 'linear'))),
    'TimeSeries': (('data', 'matrix'), ('base_duration', 'number'), ('loop', 'bool'), ('first_column_duration', 'bool')),
}
