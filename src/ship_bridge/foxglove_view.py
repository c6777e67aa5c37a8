"""A live view of the graph in Foxglove: the contract's topics on a Foxglove WebSocket server on localhost.

``bringup.py --live --foxglove`` serves every topic a log holds but ``/clock`` through the Foxglove SDK's
WebSocket server (``ws://127.0.0.1:8765`` by default). Messages go out as the log keeps them, CDR with
the same ``ros2msg`` schemas the recorder writes into the MCAP log, the graph's own signed messages with
their tag taken off and nothing else on those topics (a copy or a forgery is not the graph's), and
stamped with the graph's sim time as the log is: the layout shipped in ``config/foxglove/ship_bridge.json``
shows a live graph and any log alike. In Foxglove: *Open connection* -> *Foxglove WebSocket*, the
URL bringup prints; then *Import layout*.

The SDK is an optional dependency (``pip install -e '.[foxglove]'``; the test extra has it).
"""

from __future__ import annotations

from typing import Any

from ship_msgs.cdr import stamp_of
from ship_msgs import convert
from ship_msgs import topics as T
from ship_msgs.auth import LinkKey

#: Where the view listens (the Foxglove SDK's default port), on this host only.
HOST, PORT = "127.0.0.1", 8765


class FoxgloveView:
    """Subscriptions on ``node`` to the contract's topics, relayed to a Foxglove WebSocket server.

    Parameters
    ----------
    node : rclpy.node.Node
        The node that subscribes (bringup's status node): no separate process.
    key : LinkKey
        The run's key: on the signed topics only what carries its tag is shown.
    port : int
        TCP port on 127.0.0.1; 0 picks a free one (see :attr:`port`).
    """

    def __init__(self, node, key: LinkKey, port: int = PORT):
        import foxglove  # bringup checked it is installed before the graph started

        from ship_bridge.schemas import message_definition

        self._context = foxglove.Context()  # its own: nothing else in the process logs to these channels
        self.now_ns = 0  # sim time of the latest state: the log time of every message, as in the recorder's log
        self.relayed = 0
        self.key = key
        self._channels: dict[str, Any] = {}
        for topic in T.RECORDED:  # what a log holds
            if topic is T.CLOCK:  # the sim time is in every stamp
                continue
            schema = foxglove.Schema(name=topic.type_name, encoding="ros2msg", data=message_definition(topic.type_name).encode())
            self._channels[topic.name] = foxglove.Channel(topic.name, schema=schema, message_encoding="cdr", context=self._context)
            node.create_subscription(topic.msg_class, topic.name, self._relay(topic), topic.qos.recorder(), raw=True)
        # started once every channel exists: a client that connects sees the whole contract in its first advertisement
        self.server = foxglove.start_server(name="ship-bridge", host=HOST, port=port, context=self._context)

    @property
    def port(self) -> int:
        return self.server.port

    @property
    def url(self) -> str:
        return f"ws://{HOST}:{self.port}"

    def _relay(self, topic: T.Topic):
        channel = self._channels[topic.name]
        is_state = topic is T.STATE

        def on_message(data: bytes) -> None:
            if topic.signed:
                data = convert.untag(topic.name, data, self.key)
                if data is None:
                    return  # not the graph's own
            if is_state:
                self.now_ns = max(self.now_ns, stamp_of(data)[0] or 0)
            channel.log(bytes(data), log_time=self.now_ns)
            self.relayed += 1

        return on_message

    def stop(self) -> None:
        self.server.stop()

