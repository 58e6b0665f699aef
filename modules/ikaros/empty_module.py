from .base import IkarosModule


class Module(IkarosModule):
    """Ikaros's bare ``class="Module"``: a module with no ports and no code; it does nothing.

    Ikaros 3 accepts ``class="Module"`` (the kernel's base class, no ``.ikc`` of its own):
    the module is set up and ticked with no effect (``KernelTests/test_17`` uses it through
    ``class="@empty_module"``). Its attributes other than Ikaros's are ignored, as Ikaros
    ignores attributes no parameter declares. Unlike Ikaros, which drops ("prunes") a
    connection into a port the module lacks, a connection into it is an error here.
    """

    def tick(self):
        pass                            # nothing to compute: the module has no ports
