"""A plugin module: importing it registers ``soft-blf`` (``coverage-ctrl sweep ... --plugin soft_blf_plugin``)."""

from soft_blf import register

register()
