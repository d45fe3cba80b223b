"""The project's own FMUs: the C sources of the plants and the seeds' blocks (one folder
per model, described by its ``model.json``; the shared FMI core in ``common/``) and the
factory that builds them (:mod:`cosim.models.fmu.build`). See ``models/fmu/README.md``."""
