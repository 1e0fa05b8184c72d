"""The render process of a closed-loop video: ``python -m sns_compiler.body.render_worker``
(started by :class:`sns_compiler.body.video.RenderProcess`, which explains the protocol)."""

from sns_compiler.body.video import render_main

if __name__ == "__main__":
    raise SystemExit(render_main())
