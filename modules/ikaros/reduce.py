"""Ikaros's reduce functions (``UtilityModules/ReduceFunctions``): one number from all elements."""
import numpy as np

from ikaros_py import Input, Output

from .base import IkarosModule


class _Reduce(IkarosModule):
    INPUT = Input(doc="the input (any shape)")
    OUTPUT = Output(shape=(1,), doc="the one-element result")


class Sum(_Reduce):
    """OUTPUT = the sum of all elements of INPUT (Ikaros ``ReduceFunctions/Sum``; 0 for no elements)."""

    def tick(self):
        self.OUTPUT[0] = self.INPUT.sum()


class Average(_Reduce):
    """OUTPUT = the mean of all elements of INPUT (Ikaros ``ReduceFunctions/Average``; 0 for no elements)."""

    def tick(self):
        self.OUTPUT[0] = self.INPUT.mean() if self.INPUT.size else 0.0


class Max(_Reduce):
    """OUTPUT = the largest element of INPUT (Ikaros ``ReduceFunctions/Max``)."""

    def init(self):
        if self.INPUT.size == 0:
            raise self.parameter_error("INPUT", "has no elements: an empty matrix has no max")

    def tick(self):
        self.OUTPUT[0] = np.max(self.INPUT)


class Min(_Reduce):
    """OUTPUT = the smallest element of INPUT (Ikaros ``ReduceFunctions/Min``)."""

    def init(self):
        if self.INPUT.size == 0:
            raise self.parameter_error("INPUT", "has no elements: an empty matrix has no min")

    def tick(self):
        self.OUTPUT[0] = np.min(self.INPUT)
