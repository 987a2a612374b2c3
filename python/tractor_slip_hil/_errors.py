"""The exception a Python controller's failure becomes after its run."""


class ControllerError(RuntimeError):
    """A Python controller raised: the ECU took its safe state (ControllerFault) during the run,
    and the run is reported as this error, with the controller's own exception as its cause."""


def raise_controller_error(where, exc):
    raise ControllerError(f"{where} raised {type(exc).__name__}: {exc}") from exc
