#!/usr/bin/python3
"""A real local HTTP server that speaks the OpenAI chat-completions protocol with SCRIPTED answers, for
the integration tests and the bench of `affordance infer / judge / rewrite / engine`.

    openai_server.py --script SCRIPT.json [--log REQUESTS.jsonl] [--port 0]

Listens on 127.0.0.1 only; prints "PORT <n>" on stdout once it is listening (port 0: the OS picks one).

POST /v1/chat/completions (any path ending in /chat/completions) is answered from the script:

    {"default": ANSWER,                      # when no rule matches (absent: 404 with an error body)
     "rules": [{"match": "TEXT", "answers": [ANSWER, ANSWER, ...]}, ...]}

A rule matches when TEXT occurs in the request's text parts (every message's text, concatenated with
"\n"); "*" matches anything. The first matching rule wins; its k-th matching request gets answers[k]
(the last one repeats). ANSWER is one of:

    {"content": "...", "usage": {...}}      # 200, a normal chat.completion (usage made up when absent)
    {"content": "...", "delay": S}          # sleeps S seconds first (the client's timeout fires when S is longer)
    {"content": "...", "slow": S}           # 200, the body trickled out over S seconds
    {"status": 500, "body": "..."}          # that status and body (5xx, 400, 401, ...)
    {"status": 429, "retry_after": "2"}     # with a Retry-After header; "date:+N" sends an HTTP date N s ahead
    {"fault": "truncate"}                   # Content-Length larger than what is sent, then the socket closes
    {"fault": "malformed"}                  # 200 with a body that is not JSON
    {"fault": "nochoices"}                  # 200 with JSON that has no choices
    {"fault": "drop"}                       # closes the connection without answering

"content" may hold "{echo_marker}": replaced by the first "[[...]]" marker found in the request text
(for the bench and order-independent scripts).

Every request is appended to the log (one JSON line: time, path, the Authorization header, the answer
kind, and the parsed body) before it is answered, unless --no-log. GET /v1/models lists one model.
"""
import argparse
import email.utils
import json
import re
import socket
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer


class Script:
    def __init__(self, spec):
        self.default = spec.get("default")
        self.rules = spec.get("rules", [])
        self.counts = [0] * len(self.rules)
        self.lock = threading.Lock()

    def answer_for(self, text):
        with self.lock:
            for k, rule in enumerate(self.rules):
                m = rule.get("match", "*")
                if m == "*" or m in text:
                    answers = rule["answers"]
                    a = answers[min(self.counts[k], len(answers) - 1)]
                    self.counts[k] += 1
                    return a
        return self.default


def request_text(body):
    parts = []
    for msg in body.get("messages", []) if isinstance(body, dict) else []:
        c = msg.get("content")
        if isinstance(c, str):
            parts.append(c)
        elif isinstance(c, list):
            for p in c:
                if isinstance(p, dict) and p.get("type") == "text":
                    parts.append(p.get("text", ""))
    return "\n".join(parts)


def completion(content, model, usage):
    return {
        "id": "chatcmpl-scripted",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": model,
        "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}],
        "usage": usage or {"prompt_tokens": 1000, "completion_tokens": max(1, len(content) // 4),
                           "total_tokens": 1000 + max(1, len(content) // 4)},
    }


class Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"  # keep-alive, as real servers do
    server_version = "scripted-openai/1"

    def log_message(self, *args):  # quiet
        pass

    def send_json(self, status, obj, extra_headers=()):
        data = json.dumps(obj).encode()
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        for k, v in extra_headers:
            self.send_header(k, v)
        self.end_headers()
        self.wfile.write(data)

    def do_GET(self):
        if self.path.rstrip("/").endswith("/models"):
            self.send_json(200, {"object": "list", "data": [{"id": "scripted", "object": "model"}]})
        else:
            self.send_json(404, {"error": {"message": "unknown path " + self.path}})

    def do_POST(self):
        n = int(self.headers.get("Content-Length", "0"))
        raw = self.rfile.read(n)
        try:
            body = json.loads(raw)
        except ValueError:
            self.send_json(400, {"error": {"message": "request body is not JSON"}})
            return
        if not self.path.endswith("/chat/completions"):
            self.send_json(404, {"error": {"message": "unknown path " + self.path}})
            return
        text = request_text(body)
        a = self.server.script.answer_for(text)
        kind = "none" if a is None else (a.get("fault") or (str(a["status"]) if "status" in a else "content"))
        if self.server.log is not None:
            line = json.dumps({"t": time.time(), "path": self.path, "auth": self.headers.get("Authorization"),
                               "answer": kind, "body": body})
            with self.server.log_lock:
                self.server.log.write(line + "\n")
                self.server.log.flush()
        try:
            self.answer(a, body, text)
        except (BrokenPipeError, ConnectionResetError):
            self.close_connection = True

    def answer(self, a, body, text):
        if a is None:
            self.send_json(404, {"error": {"message": "the script has no answer for this request"}})
            return
        if a.get("delay"):
            time.sleep(float(a["delay"]))
        fault = a.get("fault")
        if fault == "drop":  # the connection goes away without an answer (a crashed worker)
            self.close_connection = True
            self.connection.shutdown(socket.SHUT_RDWR)
            return
        if fault == "malformed":
            data = b'{"id": "chatcmpl-x", "choices": [{"message": {"content": "<think>'
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)
            return
        if fault == "nochoices":
            self.send_json(200, {"id": "chatcmpl-x", "object": "chat.completion", "choices": []})
            return
        if "status" in a:
            headers = []
            ra = a.get("retry_after")
            if ra is not None:
                ra = str(ra)
                if ra.startswith("date:"):
                    ra = email.utils.formatdate(time.time() + float(ra[5:]), usegmt=True)
                headers.append(("Retry-After", ra))
            self.send_json(int(a["status"]), {"error": {"message": a.get("body", "scripted error"),
                                                        "type": "scripted"}}, headers)
            return
        content = a.get("content", "")
        if "{echo_marker}" in content:
            m = re.search(r"\[\[[^\]]*\]\]", text)
            content = content.replace("{echo_marker}", m.group(0) if m else "")
        data = json.dumps(completion(content, body.get("model", "scripted"), a.get("usage"))).encode()
        if fault == "truncate":
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data) + 100))
            self.end_headers()
            self.wfile.write(data[: len(data) // 2])
            self.wfile.flush()
            self.close_connection = True
            self.connection.shutdown(socket.SHUT_RDWR)
            return
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        slow = float(a.get("slow", 0))
        if slow > 0:
            chunks = 5
            step = (len(data) + chunks - 1) // chunks
            for i in range(chunks):
                self.wfile.write(data[i * step:(i + 1) * step])
                self.wfile.flush()
                time.sleep(slow / chunks)
        else:
            self.wfile.write(data)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--script", required=True)
    ap.add_argument("--log")
    ap.add_argument("--no-log", action="store_true")
    ap.add_argument("--port", type=int, default=0)
    args = ap.parse_args()
    with open(args.script) as f:
        script = Script(json.load(f))

    class Server(ThreadingHTTPServer):
        daemon_threads = True
        request_queue_size = 256

    srv = Server(("127.0.0.1", args.port), Handler)
    srv.script = script
    srv.log = open(args.log, "a") if args.log and not args.no_log else None
    srv.log_lock = threading.Lock()
    print(f"PORT {srv.server_address[1]}", flush=True)
    try:
        srv.serve_forever(poll_interval=0.05)
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    sys.exit(main())
