# conda users: `conda env create -f environment.yml && conda activate kinelab`
# Keep in step with pyproject.toml (tests/test_packaging.py checks that both list the same packages).
name: kinelab
channels:
  - conda-forge
dependencies:
  - python>=3.10
  - pip
  - numpy>=1.24
  - scipy>=1.10
  - threadpoolctl>=3.1
  - pandas>=2.0
  - xarray>=2023.6
  - h5netcdf>=1.2
  - h5py>=3.8
  - matplotlib>=3.7
  - ipywidgets>=8.0
  - ezc3d>=1.5
  - tqdm>=4.60
  - dask>=2023.6
  - anywidget>=0.9
  - jupyterlab>=4.0
  - ipykernel>=6.0
  - pytest>=7.4
  - nbval>=0.11
  - hypothesis>=6.80
  - ruff>=0.5
  - mypy>=1.20,<2
  - c3d>=0.5
  - playwright>=1.40
  - pylsl>=1.16
  - psutil>=5.9
  - sphinx>=7.2
  - myst-nb>=1.1
  - pydata-sphinx-theme>=0.15
  - numpydoc>=1.6
  - tabulate>=0.9
  - pip:
      - -e .
