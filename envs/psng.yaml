# The environment of every job (each rule's `conda:`; `snakemake --sdm conda`): the runtime
# dependencies of pyproject.toml under their conda-forge names, and nothing for tests or style
# checks (pip install -e ".[test,lint]"). tests/test_envs.py keeps the two lists in step.
# psng itself: Snakemake runs envs/psng.post-deploy.sh in the new environment, which installs
# this checkout (editable) from the working directory. By hand:
#   conda env create -f envs/psng.yaml && conda activate psng && pip install --no-deps -e .
# The versions of a tested install, pinned: envs/requirements.lock.txt (pip). `snakemake --report`
# runs in the launching environment, not in jobs, and needs pygments there (pip extra [report]).
name: psng
channels:
  - conda-forge
  - bioconda
dependencies:
  - python>=3.10
  - pip
  - setuptools>=77   # to build psng (pyproject.toml [build-system]; 77: the license expression)
  - c-compiler       # to build psng's moments kernel (setup.py; optional: without it, the numpy kernel)
  - numpy>=1.26
  - scipy>=1.11
  - pandas>=2.1
  - pyarrow>=14
  - matplotlib>=3.8
  - pyyaml>=6
  - jsonschema>=4.18
  - camb>=1.5
  - ducc0>=0.34
  - healpy>=1.16
  - astropy>=5.0
  - pywavelets>=1.5
  - markdown-it-py>=3.0
  - snakemake>=8.0
