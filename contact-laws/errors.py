"""Error and warning types shared by every entry point of the project.

One type for a user mistake (`ParameterError`), one for leaving a fit's
domain (`ExtrapolationWarning`). Command-line tools catch `ParameterError`
and print ``error: <parameter>: <what is wrong> (valid: <range>)`` with exit
code 2, so the message must be one line.
"""


class ParameterError(ValueError):
    """A parameter has an invalid value.

    Attributes: ``param`` (its name as the user wrote it, e.g. ``--alpha``
    or ``V``), ``problem`` (what is wrong) and ``valid`` (the valid range).
    """

    def __init__(self, param, problem, valid):
        self.param, self.problem, self.valid = str(param), str(problem), str(valid)
        super().__init__(f"{self.param}: {self.problem} (valid: {self.valid})")


class ExtrapolationWarning(UserWarning):
    """A closed-form law is evaluated outside the domain it was fitted on."""


class NumericalError(RuntimeError):
    """A simulation became non-finite or left its time-step validity range."""
