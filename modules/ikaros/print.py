import sys

from ikaros_py import Input

from .base import IkarosModule, format_matrix


class Print(IkarosModule):
    """Prints its input to stdout each tick, exactly as Ikaros's ``UtilityModules/Print`` does.

    Ikaros's ``matrix::print()``: ``INPUT = {1, 2, 3}`` for a vector (numbers as C++ prints a
    float: six significant digits, ``%g``), nested braces on indented lines for a matrix; the
    name is the label of the one connection into ``INPUT`` when it has one, else ``INPUT``.
    Unconnected it prints ``INPUT = {}``.
    """

    INPUT = Input(optional=True, doc="the input to be printed (any shape)")
    INPUT.use_label = True
    INPUT.flatten = False

    def init(self):
        labels = self.input_label_list("INPUT")
        self._name = labels[0][0] if len(labels) == 1 and labels[0][0] else "INPUT"
        self._write = sys.stdout.write

    def tick(self):
        self._write(format_matrix(self.INPUT, self._name))
