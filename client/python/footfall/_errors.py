"""The one exception type of the footfall package."""

from __future__ import annotations

import grpc


class FootfallError(Exception):
    """A call failed; ``code`` is the gRPC status code, ``details`` the server's message.

    Raised for refusals by the server (``INVALID_ARGUMENT`` naming the field, ``NOT_FOUND`` for an
    unknown level, ``UNAUTHENTICATED``, ``RESOURCE_EXHAUSTED``...), for a server that is not there
    (``UNAVAILABLE``), for a deadline that passed (``DEADLINE_EXCEEDED``) and for input this
    package checks before sending (``INVALID_ARGUMENT``, naming the argument).
    """

    def __init__(self, code: grpc.StatusCode, details: str) -> None:
        super().__init__(f"{code.name}: {details}")
        self.code: grpc.StatusCode = code
        self.details: str = details


def invalid(message: str) -> FootfallError:
    return FootfallError(grpc.StatusCode.INVALID_ARGUMENT, message)


def from_rpc_error(error: grpc.RpcError) -> FootfallError:
    """grpc.RpcError (a call's failure) -> FootfallError with the same code and message."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    details = error.details() if hasattr(error, "details") else str(error)
    return FootfallError(code or grpc.StatusCode.UNKNOWN, details or "")


_CODES_BY_VALUE = {code.value[0]: code for code in grpc.StatusCode}


def code_from_int(value: int) -> grpc.StatusCode:
    """A status code number (CorrectionFrame.error_code) -> grpc.StatusCode."""
    return _CODES_BY_VALUE.get(int(value), grpc.StatusCode.UNKNOWN)
