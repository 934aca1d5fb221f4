# Software of every job. The jobs also need the lga package itself: `pip install -e .` in the
# repository (pyproject.toml pins the same libraries); conda is not needed to run the workflow.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python >=3.11
  - numpy >=1.26
  - numba >=0.60,<0.69
  - pandas >=2.1
  - pyarrow >=15
  - scipy >=1.15
  - matplotlib-base >=3.8
  - seaborn-base >=0.13
  - pillow >=10
  - pyyaml >=6
