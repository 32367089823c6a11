"""Input and output: the scenario schema built from the registry (:mod:`~snakectl.io.schema`),
loading and its one-paragraph errors (:mod:`~snakectl.io.loading`,
:mod:`~snakectl.io.errors`), the validated scenario (:mod:`~snakectl.io.scenario`), run folders
(:mod:`~snakectl.io.run`), the Rerun recording (:mod:`~snakectl.io.recording`), the paper's
figures (:mod:`~snakectl.io.figures`) and the generated key table
(:mod:`~snakectl.io.schema_doc`)."""
