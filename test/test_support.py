"""The tests' own helpers, held to what the nodes' clients do."""
import threading

from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.task import Future
from std_srvs.srv import Trigger


def test_a_probe_sends_again_when_a_server_drops_its_answer(probe):
    # rmw_fastrtps drops an answer whose client it has not discovered 100 ms after the request came;
    # this server never answers its first request, as such a server does
    server, client = probe('/dropping'), probe('/dropping')
    requests, never = [], Future()

    async def answer(request, response):
        requests.append(request)
        if len(requests) == 1:
            await never
        response.success, response.message = True, f'answer {len(requests)}'
        return response

    server.node.create_service(Trigger, 'reset', answer, callback_group=ReentrantCallbackGroup())
    stop = threading.Event()

    def serve():
        while not stop.is_set():
            server.executor.spin_once(timeout_sec=0.05)
    spinning = threading.Thread(target=serve)
    spinning.start()
    try:
        reply = client.call(client.node.create_client(Trigger, 'reset'), Trigger.Request(), timeout=10.0)
    finally:
        stop.set()
        spinning.join()
    assert reply.message == 'answer 2' and len(requests) == 2
