"""Vehicle design by optimisation on the model graph: a specification (:mod:`handling.design.spec`),
its NLP (:mod:`handling.design.problem`) and the verified result (:mod:`handling.design.run`)."""

from .run import DesignResult, TargetRow, design
from .spec import DesignSpec, read_spec, spec_from_dict

__all__ = ["DesignResult", "DesignSpec", "TargetRow", "design", "read_spec", "spec_from_dict"]
