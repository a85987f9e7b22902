"""Counts RTPS datagrams (UDP payloads starting b'RTPS') on the interfaces of this network namespace
but loopback, until SIGINT; then prints ``rtps N frames M``. The hosts test runs it on the machine
(where it must see none) and in its bridge's namespace (where the tuning's traffic must show)."""
import signal
import socket
import struct
import sys

ETH_P_ALL = 0x0003


def main() -> None:
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
    sock.settimeout(0.2)
    rtps = frames = 0
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    print('counting', flush=True)
    while not stop:
        try:
            frame, where = sock.recvfrom(65535)
        except (socket.timeout, InterruptedError):
            continue
        if where[0] == 'lo' or where[2] == socket.PACKET_OUTGOING and where[0].startswith('b'):
            continue   # loopback; on the bridge, each frame once (as it enters a port)
        frames += 1
        if len(frame) > 42 and struct.unpack('!H', frame[12:14])[0] == 0x0800 and frame[23] == 17:
            start = 14 + (frame[14] & 0x0F) * 4 + 8
            rtps += frame[start:start + 4] == b'RTPS'
    print(f'rtps {rtps} frames {frames}', flush=True)
    sys.exit(0)


if __name__ == '__main__':
    main()
