import math

from ikaros_py import Output, Parameter

from .base import IkarosModule, parse_choice

TYPES = ("sine", "triangle", "ramp", "square", "ticksquare")
TWO_PI = 2 * math.pi


class FunctionGenerator(IkarosModule):
    """A periodic function of time (Ikaros ``UtilityModules/FunctionGenerator``).

    With t = Ikaros's time (tick * tick duration, the tick counted from 1) and
    p = frequency * (t + shift): OUTPUT = offset + amplitude * f, where f is sin(p) (sine),
    a 0..1..0 triangle of period 2 pi (triangle), a 0..1 ramp (ramp), 1 for the first
    ``duty`` of each period else 0 (square), or 1 when int(t) % basetime < tickduty
    (ticksquare). Note Ikaros's frequency multiplies radians: the period is 2 pi / frequency s.
    """

    type = Parameter(default="sine", type="str", choices=TYPES + ("0", "1", "2", "3", "4"),
                     doc="type of function: sine, triangle, ramp, square, ticksquare (or its index 0..4)")
    offset = Parameter(default=0.0, doc="DC offset")
    amplitude = Parameter(default=1.0, doc="amplitude of the function")
    frequency = Parameter(default=440.0, unit="rad/s", doc="frequency of the function (multiplies t + shift, in rad/s)")
    shift = Parameter(default=0.0, unit="s", doc="phase shift")
    duty = Parameter(default=0.5, doc="duty cycle for the square wave (0..1 of a period)")
    basetime = Parameter(default=100, unit="ticks", doc="base time for the ticksquare function (ticks)")
    tickduty = Parameter(default=50, unit="ticks", doc="duty cycle for the ticksquare function (ticks)")
    OUTPUT = Output(shape=(1,), doc="the generated function")

    def init(self):
        self._kind = parse_choice(self.type, TYPES, "type")

    def parameters_changed(self, names):      # /control may set type between ticks
        self.init()

    def tick(self):
        t = self.ikaros_time()
        p = self.frequency * (t + self.shift)
        k = self._kind
        if k == 0:
            f = math.sin(p)
        elif k == 1:
            v = 2 * (p / TWO_PI - math.trunc(p / TWO_PI))
            f = v if v < 1.0 else 2 - v
        elif k == 2:
            f = p / TWO_PI - math.trunc(p / TWO_PI)
        elif k == 3:
            f = 1.0 if p / TWO_PI - math.trunc(p / TWO_PI) < self.duty else 0.0
        elif k == 4:
            base, duty = int(self.basetime), int(self.tickduty)
            f = 1.0 if base and (int(t) % base) < duty else 0.0
        else:
            self.OUTPUT[0] = 0.0
            return
        self.OUTPUT[0] = self.offset + self.amplitude * f
