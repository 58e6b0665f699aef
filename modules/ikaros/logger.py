from .base import IkarosModule


class Logger(IkarosModule):
    """Does nothing; kept so that Ikaros graphs naming it load (Ikaros ``UtilityModules/Logger``).

    Ikaros's Logger once reported a model's start to the Ikaros web site; its code is
    commented out there too. It has no ports and no parameters.
    """

    def tick(self):
        pass
