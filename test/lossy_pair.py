"""The real pair process, whose simulator loses its answer to the first ``simulator/reset`` after starting the
episode, as rmw_fastrtps drops a reply when the client's reader is not matched within 100 ms (seen in CI:
"failed to send response (timeout)"). Run as the pair is: ``python test/lossy_pair.py --ros-args ...``."""
import sys

import rclpy.service

_send = rclpy.service.Service.send_response
_dropped = []


def _send_response(self, response, header):
    if self.srv_name.endswith('simulator/reset') and not _dropped:
        _dropped.append(response.message)
        print(f'lossy_pair: dropped the answer to simulator/reset ({response.message})', file=sys.stderr, flush=True)
        return None
    return _send(self, response, header)


rclpy.service.Service.send_response = _send_response

if __name__ == '__main__':
    from dronetune_ros.nodes.pair import main
    sys.exit(main())
