"""The passes of the fleet loader (:mod:`playcall.fleet.loader` runs them): the shared
:mod:`~playcall.fleet.load.context`, the first pass :mod:`~playcall.fleet.load.read`
(with :mod:`~playcall.fleet.load.world` and :mod:`~playcall.fleet.load.network`) and the
second, :mod:`~playcall.fleet.load.resolve`."""
