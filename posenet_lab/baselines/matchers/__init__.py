"""One module per family of feature matchers, each registering its baselines in
:data:`~posenet_lab.baselines.features.MATCHERS`.

``posenet_lab.baselines`` imports every module here (:func:`~posenet_lab.registry.import_submodules`): a new
baseline is a new module with a ``@MATCHERS.register(name)`` factory, and nothing else to edit.
"""
