// trical.wasm (trical.wasm.gz, web/build.sh: the C core's sources and web/src/trical_wasm.c) loaded and wrapped: the line
// scanner, strtod over its numbers, trical_calibrate with settings by name, the stream calibrator and
// its settle rule, the coverage cells. A reactor module: no WASI calls are made but the few stubs below.

const SENSORS = { accel: 0, mag: 1 };

function wasiStubs(memoryRef) {
  const ENOSYS = 52;
  return {
    fd_write: (fd, iovs, n, written) => {
      const v = new DataView(memoryRef.memory.buffer);
      let total = 0;
      for (let i = 0; i < n; i++) total += v.getUint32(iovs + 8 * i + 4, true);
      v.setUint32(written, total, true);
      return 0;
    },
    fd_close: () => 0,
    fd_seek: () => ENOSYS,
    fd_fdstat_get: () => ENOSYS,
    proc_exit: (c) => { throw new Error("trical.wasm exited " + c); },
    environ_sizes_get: (a, b) => { const v = new DataView(memoryRef.memory.buffer); v.setUint32(a, 0, true); v.setUint32(b, 0, true); return 0; },
    environ_get: () => 0,
    args_sizes_get: (a, b) => { const v = new DataView(memoryRef.memory.buffer); v.setUint32(a, 0, true); v.setUint32(b, 0, true); return 0; },
    args_get: () => 0,
    clock_time_get: () => ENOSYS,
    random_get: () => 0,
  };
}

// The glue writes each double as "x" and its 16 hex digits (exact; no printf in the module).
const bits = new DataView(new ArrayBuffer(8));
function revive(key, value) {
  if (typeof value === "string" && value.length === 17 && value[0] === "x") {
    bits.setUint32(0, parseInt(value.slice(1, 9), 16));
    bits.setUint32(4, parseInt(value.slice(9), 16));
    return bits.getFloat64(0);
  }
  return value;
}

// The module's bytes: web/build.sh gzips them (1f 8b), which a server that knows .gz as an encoding has
// already undone; anything else is taken as it is and WebAssembly says whether it is a module.
async function inflated(bytes) {
  const head = new Uint8Array(ArrayBuffer.isView(bytes) ? bytes.buffer : bytes, bytes.byteOffset || 0, 2);
  if (head[0] !== 0x1f || head[1] !== 0x8b) return bytes;
  if (typeof DecompressionStream === "undefined") throw new Error("this browser has no DecompressionStream (gzip)");
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
  return new Response(stream).arrayBuffer();
}

export class Core {
  static async load(source) {
    const ref = {};
    const imports = { wasi_snapshot_preview1: new Proxy(wasiStubs(ref), { get: (o, k) => o[k] || (() => 52) }) };
    let bytes = source;
    if (!(source instanceof ArrayBuffer || ArrayBuffer.isView(source))) {
      const response = await fetch(source || new URL("./trical.wasm.gz", import.meta.url));
      if (!response.ok) throw new Error(`${response.url}: HTTP ${response.status}`);
      bytes = await response.arrayBuffer();
    }
    const instance = (await WebAssembly.instantiate(await inflated(bytes), imports)).instance;
    ref.memory = instance.exports.memory;
    if (instance.exports._initialize) instance.exports._initialize();
    return new Core(instance.exports);
  }

  constructor(x) {
    this.x = x;
    this.names = this._json(x.tw_names());
  }

  get heap() { return new Uint8Array(this.x.memory.buffer); }

  _json(ptr) {
    const len = this.x.tw_out_len();
    const text = new TextDecoder().decode(new Uint8Array(this.x.memory.buffer, ptr, len));
    return JSON.parse(text, revive);
  }

  _put(bytes) {
    const p = this.x.tw_alloc(bytes.length);
    this.heap.set(bytes, p);
    return p;
  }

  // trical_scan_text over the bytes: {shapes: one string (bytes as Latin-1) a line, numbers: Uint8Array}.
  scan(bytes) {
    const x = this.x;
    const text = this._put(bytes);
    const shapes = x.tw_alloc(bytes.length + 1);
    const numbers = x.tw_alloc(bytes.length + 1);
    const len = x.tw_scan(text, bytes.length, shapes, bytes.length, numbers);
    const heap = this.heap;
    const sb = heap.subarray(shapes, shapes + len);
    let s = "";
    for (let i = 0; i < sb.length; i += 8192) s += String.fromCharCode.apply(null, sb.subarray(i, i + 8192));
    const lines = s.split("\n");
    if (lines.length && lines[lines.length - 1] === "") lines.pop();
    const out = { shapes: lines, numbers: heap.slice(numbers, numbers + bytes.length) };
    x.tw_free(text); x.tw_free(shapes); x.tw_free(numbers);
    return out;
  }

  // strtod over whitespace-separated numbers: at most max of them.
  parseNumbers(bytes, max) {
    const x = this.x;
    const text = this._put(bytes);
    const out = x.tw_alloc(8 * Math.max(max, 1));
    const n = x.tw_parse_numbers(text, bytes.length, out, max);
    const values = new Float64Array(this.x.memory.buffer.slice(out, out + 8 * n));
    x.tw_free(text); x.tw_free(out);
    return values;
  }

  // Settings: trical_settings_default(sensor, method) then each {name: value} (the Python keys).
  settings(sensor, method, values) {
    const m = method == null ? -1 : this.names.methods.indexOf(method);
    this.x.tw_settings_reset(SENSORS[sensor], m);
    for (const [k, v] of Object.entries(values || {})) {
      const name = new TextEncoder().encode(k + "\0");
      const p = this._put(name);
      const ok = this.x.tw_setting(p, v);
      this.x.tw_free(p);
      if (!ok) throw new Error("no setting " + k);
    }
  }

  // trical_calibrate of data (Float64Array, 3 a row) with the settings set: the result (binding's keys).
  calibrate(data) {
    const x = this.x;
    const n = data.length / 3;
    const p = x.tw_alloc(data.byteLength);
    new Float64Array(x.memory.buffer, p, data.length).set(data);
    x.tw_calibrate(p, n);
    x.tw_free(p);
    return this._json(x.tw_out());
  }

  streamInit(capacity) { return this.x.tw_stream_init(capacity); }
  streamAdd(v) { return this.x.tw_stream_add(v[0], v[1], v[2]); }
  streamCount() { return this.x.tw_stream_count(); }
  streamSeen() { return this.x.tw_stream_seen(); }
  streamReadings() {
    const n = this.streamCount();
    const p = this.x.tw_stream_readings();
    return new Float64Array(this.x.memory.buffer.slice(p, p + 24 * n));
  }
  streamCoverage() {
    const [fraction, gapDeg, gx, gy, gz] = this._json(this.x.tw_stream_coverage());
    return { fraction, gapDeg, gapDirection: [gx, gy, gz] };
  }
  // trical_stream_calibrate: [result (binding's keys), slot for streamSettled or -1].
  streamCalibrate() { const slot = this.x.tw_stream_calibrate(); return [this._json(this.x.tw_out()), slot]; }
  streamSettled(earlier, later, tolerance) { return this.x.tw_stream_settled(earlier, later, tolerance) === 1; }

  coverageCell(u) { return this.x.tw_coverage_cell(u[0], u[1], u[2]); }
  coverageCenter(cell) { return this._json(this.x.tw_coverage_center(cell)); }
}
