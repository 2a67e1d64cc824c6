# Read the Docs: the site of docs/ (Sphinx + sphinx-gallery), the tutorials run on the small budget.
version: 2
build:
  os: ubuntu-24.04
  tools:
    python: "3.12"
sphinx:
  configuration: docs/conf.py
  fail_on_warning: true
python:
  install:
    - method: pip
      path: .
      extra_requirements:
        - docs
