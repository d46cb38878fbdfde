"""Figures and reports: matplotlib figures (``ax=`` in, Axes out); no physics here."""
