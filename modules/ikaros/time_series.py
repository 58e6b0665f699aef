import numpy as np

from ikaros_py import Output, Parameter, State

from .base import IkarosModule


def _output_shape(module):
    """(columns of data, less one with first_column_duration)"""
    data = np.atleast_1d(module.data)
    if data.ndim <= 1:
        return (data.size,)
    return (max(0, data.shape[-1] - (1 if module.first_column_duration else 0)),)


class TimeSeries(IkarosModule):
    """Outputs the rows of ``data`` one at a time (Ikaros ``UtilityModules/TimeSeries``).

    As Ikaros's: each tick OUTPUT is the current row, then the time position advances by
    the tick duration (s); every ``base_duration`` s (times the row's first column with
    ``first_column_duration``) the next row becomes current and TRIG is 1 for that tick.
    After the last row it stays there unless ``loop``. A vector ``data`` is output as it is.
    """

    data = Parameter(default=[[1, 2, 3], [4, 5, 6], [7, 8, 9]], type="array",
                     doc="rows of samples to emit over time (an Ikaros matrix: '1, 2; 3, 4')")
    base_duration = Parameter(default=1.0, unit="s", doc="duration of a step with duration multiplier 1")
    loop = Parameter(default=False, doc="wrap to the first sample after the last sample")
    first_column_duration = Parameter(default=False, doc="interpret the first column as the step duration multiplier")
    OUTPUT = Output(shape=_output_shape, doc="current sample from the time series")
    TRIG = Output(shape=(1,), doc="1 for one tick when the active sample advances, else 0")
    _position = State(doc="time spent on the active sample, s")
    _index = State(doc="row of the active sample")

    def init(self):
        self._position = 0.0
        self._index = 0
        self.TRIG[0] = 0.0
        self._emit()

    def _rows(self):
        return np.atleast_1d(self.data)

    def _step_duration(self, rows) -> float:
        if not self.first_column_duration or rows.ndim < 2 or rows.shape[1] == 0:
            return 1.0
        d = float(rows[self._index, 0])
        return d if d > 0 else 1.0

    def _emit(self):
        rows = self._rows()
        if rows.size == 0:
            return
        if rows.ndim <= 1:
            self.OUTPUT[...] = rows
        elif self.first_column_duration:
            self.OUTPUT[...] = rows[self._index, 1:]
        else:
            self.OUTPUT[...] = rows[self._index]

    def tick(self):
        self.TRIG[0] = 0.0
        rows = self._rows()
        if rows.size == 0:
            return
        self._emit()
        if rows.ndim <= 1 or self.base_duration <= 0:
            return
        count = rows.shape[0]
        self._position += self.dt
        while self._position >= self.base_duration * self._step_duration(rows):
            self._position -= self.base_duration * self._step_duration(rows)
            self._index += 1
            if self.loop:
                self._index %= count
            elif self._index >= count:
                self._index = count - 1
                self._position = 0.0
                break
            self.TRIG[0] = 1.0
