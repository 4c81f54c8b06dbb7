"""The paper's analyses (Section 5): statistics, residence time, bubbles, correlations.

Modules, one job each: ``grid`` (geometry, interpolation), ``statistics`` (profiles versus
height), ``bed_height``, ``residence_time`` (tracers, Eq. 23), ``bubbles`` (identification,
Eqs. 24-32), ``tracking`` (tracks, rise velocity), ``correlations`` (Eqs. 22, 33, 34),
``hooks`` (on-the-fly use), ``storage`` (files under ``RUN_DIR/analysis/``).
See docs/analysis.md.
"""
