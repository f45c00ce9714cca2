"""playcall.fleet: a fleet in the field.

Vehicle agents run their controllers and talk to the operator over a message bus
(Zenoh, or an in-process bus with the same semantics); play calls are authenticated;
everything that happens is written to a SQLite mission log that can be replayed.
The reference is docs/fleet.md.

* :mod:`playcall.fleet.model`, :mod:`playcall.fleet.loader`: the fleet file;
* :mod:`playcall.fleet.messages`: key expressions, message schemas, HMAC;
* :mod:`playcall.fleet.bus`: the :class:`~playcall.fleet.bus.Bus` protocol and the
  in-process :class:`~playcall.fleet.bus.EmbeddedBus`;
  :mod:`playcall.fleet.zenohbus`: :class:`~playcall.fleet.zenohbus.ZenohBus`;
* :mod:`playcall.fleet.agent`: the vehicle agent;
* :mod:`playcall.fleet.operator`: play calls, the fleet monitor, running a fleet;
* :mod:`playcall.fleet.missionlog`: the mission log and its replay;
* :mod:`playcall.fleet.bench`: latency and capacity benchmarks;

The ``playcall`` subcommands that run all this are in :mod:`playcall.cli.fleet`.
"""
