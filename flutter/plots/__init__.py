"""Figures of the flutter results (results keep their ``.plot()``; nothing here calls ``show``).

* ``sweep``: V-g, V-f, root locus; ``response``: time responses and the s-plane of the inversion;
* ``comparison``: root loci of several aerodynamic models.

The public names are those of the modules' ``__all__``, loaded on first use (``flutter._exports``).
"""
from flutter._exports import lazy_package

__getattr__, __dir__ = lazy_package(__name__, ("comparison", "response", "sweep"))
