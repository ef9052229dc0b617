"""Caches: results of slow deterministic computations kept on disk (:mod:`.memo`) and the file
locks that let several processes share them (:mod:`.filelock`).

May import: the core modules (:mod:`squeal.paths`) and the standard library. Nothing above.
"""
