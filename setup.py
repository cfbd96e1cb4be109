"""Maps the top-level ``export/`` folder to the import name ``densetnt_export``."""

from setuptools import find_packages, setup

densetnt = find_packages(include=["densetnt", "densetnt.*"])
export = ["densetnt_export"] + [f"densetnt_export.{p}" for p in find_packages("export")]
setup(
    packages=densetnt + export,
    package_dir={"densetnt_export": "export"},
    package_data={"densetnt": ["configs/*.yaml"]},
)
