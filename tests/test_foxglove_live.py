"""`simulate --foxglove`: the run served live to the Foxglove app over foxglove-sdk's
WebSocket server on loopback, read back by a WebSocket client speaking its protocol."""

from __future__ import annotations

import asyncio
import json
import struct

import pytest
from ros_support import require_loopback_only

from gear_vib_node.config.params import Params

pytest.importorskip("foxglove")

OVER = {"realtime.factor": 0.0, "view.audio": "pinion_bearing_y",
        "view.waveforms": ["sensor.pinion_bearing_y"]}


def test_every_topic_is_served_with_its_schema_and_the_recorded_bytes():
    require_loopback_only()
    from tornado.websocket import websocket_connect

    from gear_vib_node.config.runmeta import RunMeta
    from gear_vib_node.contract.topics import published_topics
    from gear_vib_node.numerics.simulation import Simulation
    from gear_vib_node.runtime.pipeline import StreamMessages
    from gear_vib_node.viewing.foxglove import FoxgloveOutlet

    params = Params.resolve(overrides=OVER)
    outlet = FoxgloveOutlet(params, 0)
    outlet.open(RunMeta.of(params, 10**18))
    assert outlet.url == f"ws://127.0.0.1:{outlet.port}" and outlet.port > 0
    sim = Simulation(params)
    chunks = [sim.run_samples(2560) for _ in range(3)]
    wanted = ("/sensor", "/summary", "/audio")

    async def client():
        ws = await websocket_connect(f"ws://127.0.0.1:{outlet.port}",
                                     subprotocols=["foxglove.sdk.v1"])
        info = json.loads(await ws.read_message())
        assert info["op"] == "serverInfo" and info["name"] == "gear_vib_node"
        adv = json.loads(await ws.read_message())
        assert adv["op"] == "advertise"
        channels = {c["topic"]: c for c in adv["channels"]}
        ids = {}
        for i, topic in enumerate(wanted, 1):
            ids[i] = topic
        await ws.write_message(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": channels[t]["id"]} for i, t in ids.items()]}))
        await asyncio.sleep(0.5)  # the server takes the subscription in its own thread
        loop = asyncio.get_running_loop()
        for c in chunks:
            await loop.run_in_executor(None, outlet.write, c)
        got = []
        while len(got) < 3 * len(wanted):
            m = await asyncio.wait_for(ws.read_message(), 10)
            if isinstance(m, bytes) and m[0] == 1:  # MessageData
                sub, ts = struct.unpack_from("<IQ", m, 1)
                got.append((ids[sub], ts, bytes(m[13:])))
        ws.close()
        return channels, got

    try:
        channels, got = asyncio.run(client())
    finally:
        outlet.close()
    made = published_topics(params, True)
    assert set(channels) == {n if n.startswith("/") else f"/{n}" for n in made}
    assert all(c["encoding"] == "cdr" and c["schemaEncoding"] == "ros2msg"
               for c in channels.values())
    assert channels["/audio"]["schemaName"] == "foxglove_msgs/msg/RawAudio"
    # the bytes are those of the recordings: the same messages made again from the chunks
    again = StreamMessages(params, 10**18)
    expected = [(f"/{m.topic}", m.time_ns, m.data) for c in chunks for m in again.chunk(c)
                if f"/{m.topic}" in wanted]
    assert sorted(got) == sorted(expected)


def test_simulate_needs_an_output_or_a_server(capsys):
    from gear_vib_node.cli import main

    assert main(["simulate", "--duration", "0.1"]) == 2
    assert "give --out FILE (or --foxglove" in capsys.readouterr().err
