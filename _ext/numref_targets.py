"""``{numref}`` resolved without unpickling the target page once per reference.

To number a ``{numref}`` link Sphinx (7.4, ``StandardDomain._resolve_numref_xref``) needs the
target node, to tell a figure from a table or a section; it gets it by unpickling the *whole*
doctree of the target page, again for every reference. The book's chapters have about 45
numbered references to pages whose doctrees are 35-190 kB of executed outputs, and the main process
resolves every page's references one after another before the pages are written: measured on
the second build, 2.0 s of the 4.4 s that writing the pages took (load ~8).

This extension registers the standard domain again (``app.add_domain(..., override=True)``,
Sphinx's documented way to replace a domain) as a subclass whose only change is that lookup:
while one ``numref`` is resolved, ``env.get_doctree`` answers from a cache holding each page's
doctree once. Sphinx's own code does the rest unchanged (which node, its number, the link's
title). The cached doctrees are only read there -- the node's type and ids -- never changed,
and never handed to anything that changes a doctree (``get_and_resolve_doctree`` still unpickles
its own copy). The cache is emptied when a build starts writing and when it ends, so it only
ever holds the doctrees of the build being written.
"""

from __future__ import annotations

from sphinx.domains.std import StandardDomain

_DOCTREES: dict[str, object] = {}


class NumrefCachedStandardDomain(StandardDomain):
    """Sphinx's standard domain, with a ``numref``'s target page unpickled once per build."""

    def _resolve_numref_xref(self, env, fromdocname, builder, typ, target, node, contnode):
        unpickle = env.get_doctree

        def cached(docname):
            if docname not in _DOCTREES:
                _DOCTREES[docname] = unpickle(docname)
            return _DOCTREES[docname]

        env.get_doctree = cached  # this call's own lookup; the method is back right after
        try:
            return super()._resolve_numref_xref(env, fromdocname, builder, typ, target, node,
                                                contnode)
        finally:
            del env.get_doctree


def _forget(*args) -> None:
    _DOCTREES.clear()


def setup(app):
    app.add_domain(NumrefCachedStandardDomain, override=True)
    app.connect("write-started", _forget)
    app.connect("build-finished", _forget)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
