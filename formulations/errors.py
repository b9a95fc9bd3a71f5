"""The root of rip_opt's exception tree.

:class:`RipOptError` lives here, in the one package every other part of rip_opt may import, so that
the formulations' own errors (:class:`~rip_opt.formulations.cbf_qp.CbfQpError`,
:class:`~rip_opt.formulations.info_refine.InfoRefineError`) sit under the same root as the rest of
the library's while ``rip_opt.formulations`` still imports nothing else of rip_opt.  Import it as
:class:`rip_opt.errors.RipOptError` (or ``rip_opt.RipOptError``); this module is its home, not its
address.
"""

from __future__ import annotations

__all__ = ["RipOptError"]


class RipOptError(Exception):
    """Base class of every error raised by rip_opt."""

    __module__ = "rip_opt.errors"
