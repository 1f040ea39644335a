"""Figures and tables of the thesis's analyses, ROS-free (issue 6).

* :func:`run_analysis` runs one registered analysis (``analyses()`` lists them, each with the
  thesis figure it corresponds to) and returns a :class:`Result`: a matplotlib figure (headless,
  no pyplot) and the numbers behind it, written by ``Result.save(dir)`` as PNG, JSON and CSV.
* :func:`build_report` (``cableloop report``) writes every analysis and the table of the thesis's
  numbers (:func:`thesis_rows`) as one HTML page.

Modules: ``ch2`` ... ``ch7`` (the analyses of each chapter), ``table`` (thesis numbers),
``html`` (the page), ``mechanisms`` (two thesis variants that are not shipped configs),
``printed`` (the thesis's printed equations, for comparison), ``core``, ``maps``, ``progress``.
"""
from .catalog import analyses, get_analysis, run_analysis
from .core import REGISTRY, Analysis, MechSpec, Option, Result
from .html import build_report
from .table import Row, thesis_rows

__all__ = ["REGISTRY", "Analysis", "MechSpec", "Option", "Result", "analyses", "get_analysis", "run_analysis",
           "build_report", "Row", "thesis_rows"]
