"""OpenSim ``.osim`` import (``docs/osim-import.md`` says what is imported and how).

* :mod:`.importer` — the public entry point :func:`~collocate.osim.importer.import_osim`;
* :mod:`.osimxml` — XML parsing that keeps line numbers for error messages;
* :mod:`.functions` — OpenSim function evaluation (Constant, LinearFunction, SimmSpline, …) and quartic fits;
* :mod:`.joints` — OpenSim joints → MuJoCo body offsets, joints and couplings;
* :mod:`.mjcf_writer` — the MJCF text.
"""
