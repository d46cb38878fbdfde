def test_lazily_built_controllers_name_their_build_functions_settings():
    # tou-precool, lp-dayahead and mpc-stochastic are registered without importing their
    # modules, so their setting names are written out: they must be the build's own.
    import dataclasses
    import inspect

    from hvaclab.control import library
    from hvaclab.control.dayahead import DayAheadLP
    from hvaclab.control.precool import PreCool
    from hvaclab.control.stochastic import StochasticSettings

    assert library.PRECOOL_SETTINGS == tuple(inspect.signature(PreCool).parameters)
    assert library.DAYAHEAD_SETTINGS == tuple(inspect.signature(DayAheadLP).parameters)[1:]
    assert library.STOCHASTIC_SETTINGS == tuple(
        f.name for f in dataclasses.fields(StochasticSettings)
    )
