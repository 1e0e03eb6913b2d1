"""The one exception a spec error raises."""


class SpecError(Exception):
    pass
