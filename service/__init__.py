"""HTTP service over the ``allocator`` library (FastAPI).

``service.app.create_app`` builds the app; ``service.settings.Settings`` reads its configuration from
the environment; ``service.adapter`` turns validated requests into library calls. Run it with
``make serve`` or ``python -m service``.
"""
