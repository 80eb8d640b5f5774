"""What a recording or output file says about itself."""

from __future__ import annotations

from dataclasses import dataclass

from gear_vib_node import __version__
from gear_vib_node.params import Params


@dataclass(frozen=True)
class RunMeta:
    """Resolved parameters (JSON), package version and model variant of a run."""

    params_json: str
    version: str
    model_kind: str

    @classmethod
    def of(cls, params: Params) -> RunMeta:
        """The metadata of a run with these parameters."""
        return cls(params.to_json(), __version__, str(params["model.kind"]))
