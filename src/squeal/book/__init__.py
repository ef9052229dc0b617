"""What only the book needs: the stand-in campaign generated once (:mod:`.standin`) and the
build stamp (:mod:`.buildinfo`).

May import: everything below it. Nothing imports it but the chapters and the CLI.
"""
