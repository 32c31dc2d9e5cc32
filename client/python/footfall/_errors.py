"""The one exception type of the footfall package."""

from __future__ import annotations

from typing import Any

import grpc


class StatusCodeValue:
    """A grpc.StatusCode that may also be called, so that both idioms read it:
    ``error.code == grpc.StatusCode.NOT_FOUND`` and grpc.RpcError's ``error.code()``."""

    __slots__ = ("status",)

    def __init__(self, status: grpc.StatusCode) -> None:
        self.status = status

    def __call__(self) -> grpc.StatusCode:
        return self.status

    def __eq__(self, other: Any) -> bool:
        if isinstance(other, StatusCodeValue):
            return self.status == other.status
        return self.status == other

    def __hash__(self) -> int:
        return hash(self.status)

    @property
    def name(self) -> str:
        return self.status.name

    @property
    def value(self) -> Any:
        return self.status.value

    def __repr__(self) -> str:
        return repr(self.status)


class DetailsValue(str):
    """The message, a str that may also be called like grpc.RpcError's ``details()``."""

    def __call__(self) -> str:
        return str(self)


class FootfallError(grpc.RpcError):
    """A call failed; ``code`` is the gRPC status code, ``details`` the server's message.

    Raised for refusals by the server (``INVALID_ARGUMENT`` naming the field, ``NOT_FOUND`` for an
    unknown level, ``UNAUTHENTICATED``, ``RESOURCE_EXHAUSTED``...), for a server that is not there
    (``UNAVAILABLE``), for a deadline that passed (``DEADLINE_EXCEEDED``) and for input this
    package checks before sending (``INVALID_ARGUMENT``, naming the argument). A grpc.RpcError:
    ``code`` and ``details`` also answer as the methods ``code()`` and ``details()`` do there.
    """

    def __init__(self, code: grpc.StatusCode, details: str) -> None:
        super().__init__(f"{code.name}: {details}")
        self.code: StatusCodeValue = StatusCodeValue(code)
        self.details: DetailsValue = DetailsValue(details)

    @property
    def status_code(self) -> grpc.StatusCode:
        """The grpc.StatusCode itself."""
        return self.code.status

    def __str__(self) -> str:
        return f"{self.code.name}: {self.details}"


def invalid(message: str) -> FootfallError:
    return FootfallError(grpc.StatusCode.INVALID_ARGUMENT, message)


def from_rpc_error(error: grpc.RpcError) -> FootfallError:
    """grpc.RpcError (a call's failure) -> FootfallError with the same code and message."""
    code = error.code() if callable(getattr(error, "code", None)) else grpc.StatusCode.UNKNOWN
    details = error.details() if callable(getattr(error, "details", None)) else str(error)
    return FootfallError(code or grpc.StatusCode.UNKNOWN, details or "")


_CODES_BY_VALUE = {code.value[0]: code for code in grpc.StatusCode}


def code_from_int(value: int) -> grpc.StatusCode:
    """A status code number (CorrectionFrame.error_code) -> grpc.StatusCode."""
    return _CODES_BY_VALUE.get(int(value), grpc.StatusCode.UNKNOWN)
