"""The workflow's configuration: the file (:mod:`psng.config.schema`: schema, defaults, the
rules across keys), the plan of the Monte Carlo (:mod:`psng.config.plan`: jobs and files) and
the models it implies (:mod:`psng.config.models`: counts, foregrounds, noise, sky inputs).
``python -m psng.config FILE`` checks a file as the workflow would (:mod:`psng.config.__main__`).

Nothing is imported here, so that a job that needs the plan alone does not import the schema's
dependencies."""
