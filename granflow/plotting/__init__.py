"""Every figure granflow draws (needs the ``plot`` extra: matplotlib): a run's snapshots
(``snapshots``), the figures of an analysis (``analysis``), the paper's comparison figures
(``paper``) and a study's plots. Figure code reads plain results and arrays; nothing that
computes imports it, except to write figures at the end, lazily."""
