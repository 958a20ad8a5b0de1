"""Shared code of scripts/plot and scripts/report: reading run directories
(runs), drawing them (figures), and the paper's reference tables (tables)."""
