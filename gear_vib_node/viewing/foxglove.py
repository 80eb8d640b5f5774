"""Live viewing without ROS: the run's messages served to the Foxglove app over
foxglove-sdk's WebSocket server, on loopback only.

``gear-vib simulate --foxglove [PORT]`` adds this outlet: every topic the node would
publish (and the audio channel), the same CDR bytes with the same ros2msg schemas as the
MCAP recordings, paced at ``realtime.factor`` (0: as fast as possible), on
ws://127.0.0.1:PORT. In the Foxglove app: Open connection, Foxglove WebSocket, that URL;
layouts/foxglove.json lays it out. The server binds 127.0.0.1 and nothing else.
"""

from __future__ import annotations

import threading
from pathlib import Path

from gear_vib_node.config.params import Params
from gear_vib_node.config.runmeta import RunMeta
from gear_vib_node.contract.topics import published_topics
from gear_vib_node.contract.wire import Serialized
from gear_vib_node.errors import UserError
from gear_vib_node.host.extras import install_command
from gear_vib_node.numerics.simulation import Chunk
from gear_vib_node.runtime.pacing import Pacer

HOST = "127.0.0.1"  # loopback only: the server is for the app on this machine
MISSING = f"--foxglove needs foxglove-sdk, which is not installed: {install_command('foxglove')}"


class FoxgloveOutlet:
    """An outlet that serves each chunk's messages to Foxglove when they are due."""

    def __init__(self, params: Params, port: int = 8765, namespace: str = "/"):
        self.url = f"ws://{HOST}:{port}"
        self.path = Path(f"foxglove-{HOST}-{port}")  # the Outlet protocol's name of it
        self.params = params
        self.port = port
        self.namespace = namespace.rstrip("/")
        self.server = None
        self._channels: dict[str, object] = {}
        self._messages = None
        self._pacer = Pacer(float(params["realtime.factor"]))
        self._stop = threading.Event()
        self._anchored = False

    def open(self, meta: RunMeta) -> None:
        """Start the server (fails here, before any work, if the port is taken)."""
        try:
            import foxglove
        except ImportError as exc:
            raise UserError(MISSING) from exc
        from gear_vib_node.runtime.pipeline import StreamMessages

        try:
            self.server = foxglove.start_server(name="gear_vib_node", host=HOST,
                                                port=self.port)
        except Exception as exc:  # the SDK raises its own types for a port in use
            raise UserError(f"--foxglove {self.port}: cannot serve on {HOST} ({exc})"
                            ) from exc
        self.port = self.server.port
        self.url = f"ws://{HOST}:{self.port}"
        self._messages = StreamMessages(self.params, meta.start_ns)
        # every channel up front, so that a client sees them all when it connects
        made = published_topics(self.params, self._messages.sensors is not None)
        for name, spec in made.items():
            topic = self._absolute(name)
            self._channels[topic] = self._channel(topic, spec.type)

    def write(self, chunk: Chunk) -> None:
        """Wait for the chunk's deadline, then log its messages."""
        fs = float(self.params["output.sample_rate_hz"])
        if self._pacer.factor > 0:
            if not self._anchored:  # the first chunk after the transient is due now
                self._pacer.anchor(chunk.first_index / fs)
                self._anchored = True
            t_end = (chunk.first_index + len(chunk)) / fs
            self._pacer.wait_until(self._pacer.deadline(t_end), self._stop)
        for m in self._messages.chunk(chunk):
            self._log(m)

    def _absolute(self, name: str) -> str:
        return name if name.startswith("/") else f"{self.namespace}/{name}"

    def _log(self, m: Serialized) -> None:
        topic = self._absolute(m.topic)
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._channel(topic, m.type)
            self._channels[topic] = channel
        channel.log(bytes(m.data), log_time=m.time_ns)  # it takes bytes alone

    @staticmethod
    def _channel(topic: str, type_name: str):
        import foxglove

        from gear_vib_node.recording.schemas import message_definition

        schema = foxglove.Schema(name=type_name, encoding="ros2msg",
                                 data=message_definition(type_name).encode())
        return foxglove.Channel(topic, schema=schema, message_encoding="cdr")

    def close(self) -> None:
        """Stop serving."""
        self._stop.set()
        for channel in self._channels.values():
            channel.close()
        self._channels.clear()
        if self.server is not None:
            self.server.stop()
            self.server = None

    abort = close
