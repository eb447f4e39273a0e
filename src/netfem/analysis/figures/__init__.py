"""The paper's figures from the study dataset (matplotlib, PNG + PDF).

One module per figure; each exposes ``plot(ds, ...) -> matplotlib.figure.Figure``
and returns ``None`` when the study holds none of the cases the figure needs.
``save_figure`` writes PNG and PDF atomically.
"""
