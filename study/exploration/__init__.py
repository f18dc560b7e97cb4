"""The exploration model fitted to participants' touches (``tart fit exploration``).

:mod:`~study.exploration.sequences` turns trials and touches into visit sequences (one
touch source per trial); :mod:`~study.exploration.likelihood` holds the model's three
likelihood parts and the profile-likelihood intervals; :mod:`~study.exploration.models`
compares the next-visit models by held-out log-likelihood; :mod:`~study.exploration.fit`
fits each participant and writes the fit file (schema: :mod:`protocols.exploration`);
:mod:`~study.exploration.recovery` is the parameter-recovery check;
:mod:`~study.exploration.command` the command line.
"""

from study.exploration.fit import fit_folder, fit_visits, write_fit

__all__ = ["fit_folder", "fit_visits", "write_fit"]
