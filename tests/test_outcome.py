"""outcome: a failed result is returned, or raised as the matching PlanningError keeping it."""

from __future__ import annotations

import types

import pytest

from casadi_interp.errors import PlanningError, TargetError, UnreachableError
from casadi_interp.outcome import raise_or_return


def test_raise_or_return_keeps_the_result_on_the_exception():
    res = types.SimpleNamespace(status="max_iter", message="no convergence")
    assert raise_or_return(res, False) is res
    with pytest.raises(PlanningError, match=r"planning failed \(max_iter\): no convergence") as e:
        raise_or_return(res, True)
    assert e.value.result is res and not isinstance(e.value, UnreachableError)
    far = types.SimpleNamespace(status="unreachable", message="0.3 m too far")
    with pytest.raises(UnreachableError, match="0.3 m too far") as e:
        raise_or_return(far, True)
    assert isinstance(e.value, TargetError) and e.value.result is far
