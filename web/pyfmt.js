// Python's number formatting in JS, so that the page prints the CLI's digits: format specs
// ("g", ".3g", ".0f", "+.1f"), repr(float) and json.dumps (its separators, ensure_ascii).
// Rounding is Python's: correctly rounded on the double's exact value, ties to even.

// The exact decimal digits of |x| (x finite, not 0): [digits, exponent of the first digit].
function exact(x) {
  const s = Math.abs(x).toExponential(100); // d.ddd...e+E: 101 significant digits, exact for our purposes
  const e = s.indexOf("e");
  return [s[0] + s.slice(2, e).replace(/0+$/, ""), parseInt(s.slice(e + 1), 10)];
}

// digits rounded at position n (keep n digits, n may be <= 0), ties to even: [digits, carry].
function roundDigits(d, n) {
  if (n >= d.length) return [d.padEnd(Math.max(n, 0), "0"), 0];
  if (n < 0) return ["", 0];
  const next = d.charCodeAt(n) - 48;
  const rest = /[1-9]/.test(d.slice(n + 1));
  let keep = d.slice(0, n);
  const last = n > 0 ? d.charCodeAt(n - 1) - 48 : 0;
  const up = next > 5 || (next === 5 && (rest || last % 2 === 1));
  if (!up) return [keep, 0];
  const a = keep.split("").map(Number);
  let i = a.length - 1;
  while (i >= 0 && a[i] === 9) { a[i] = 0; i--; }
  if (i < 0) return ["1" + a.join(""), 1];
  a[i] += 1;
  return [a.join(""), 0];
}

// x with p significant digits: [digits (p of them), exponent].
function sig(x, p) {
  if (x === 0) return ["0".repeat(p), 0];
  const [d, e] = exact(x);
  const [r, carry] = roundDigits(d, p);
  return carry ? [r.slice(0, p), e + 1] : [r, e];
}

// x with n digits after the point, as a string without sign.
function fixed(x, n) {
  if (x === 0) return n > 0 ? "0." + "0".repeat(n) : "0";
  const [d, e] = exact(x);
  // the digit at position k (0-based in d) has weight 10^(e-k); keep those with e-k >= -n
  const keepN = e + n + 1;
  let intPart, frac;
  if (keepN <= 0) {
    // everything is below the last kept place: round the whole thing (possibly to 1 unit)
    const up = keepN === 0 && (d.charCodeAt(0) - 48 > 5 || (d[0] === "5" && /[1-9]/.test(d.slice(1))));
    const digits = "0".repeat(n + 1).split("");
    if (up) digits[digits.length - 1] = "1";
    const all = digits.join("");
    intPart = all.slice(0, all.length - n) || "0";
    frac = all.slice(all.length - n);
  } else {
    const [r, carry] = roundDigits(d, keepN);
    const e2 = e + carry;
    const all = r; // digits from 10^e2 down to 10^-n
    const intLen = e2 + 1;
    if (intLen <= 0) {
      intPart = "0";
      frac = "0".repeat(-intLen) + all;
    } else {
      intPart = all.slice(0, intLen).padEnd(intLen, "0");
      frac = all.slice(intLen);
    }
    frac = frac.padEnd(n, "0").slice(0, n);
  }
  intPart = intPart.replace(/^0+(?=\d)/, "");
  return n > 0 ? intPart + "." + frac : intPart;
}

function expText(e) {
  return (e < 0 ? "-" : "+") + String(Math.abs(e)).padStart(2, "0");
}

// Python format(x, spec) for specs [+][.P](g|f|e|%) and "" / "g".
export function fmt(x, spec) {
  const m = /^(\+)?(?:\.(\d+))?([gfe])?$/.exec(spec);
  if (!m) throw new Error("unsupported format " + spec);
  const plus = !!m[1];
  let p = m[2] === undefined ? 6 : parseInt(m[2], 10);
  const type = m[3] || "g";
  if (Number.isNaN(x)) return (plus ? "+" : "") + "nan";
  const neg = x < 0 || Object.is(x, -0);
  const sign = neg ? "-" : plus ? "+" : "";
  const a = Math.abs(x);
  if (a === Infinity) return sign + "inf";
  if (type === "f") return sign + fixed(a, p);
  if (type === "e") {
    const [d, e] = sig(a, p + 1);
    return sign + d[0] + (p > 0 ? "." + d.slice(1) : "") + "e" + expText(e);
  }
  if (p === 0) p = 1;
  const [d, e] = a === 0 ? ["0".repeat(p), 0] : sig(a, p);
  let s;
  if (e >= -4 && e < p) {
    if (e >= 0) s = d.slice(0, e + 1).padEnd(e + 1, "0") + "." + d.slice(e + 1);
    else s = "0." + "0".repeat(-e - 1) + d;
    s = s.replace(/0+$/, "").replace(/\.$/, "");
  } else {
    let mant = d[0] + "." + d.slice(1);
    mant = mant.replace(/0+$/, "").replace(/\.$/, "");
    s = mant + "e" + expText(e);
  }
  return sign + s;
}

// Python repr(float).
export function repr(x) {
  if (Number.isNaN(x)) return "nan";
  if (x === Infinity) return "inf";
  if (x === -Infinity) return "-inf";
  const neg = x < 0 || Object.is(x, -0);
  const s = Math.abs(x).toExponential(); // the shortest digits that read back as x
  const i = s.indexOf("e");
  const d = s[0] + (i > 2 ? s.slice(2, i) : "");
  const e = parseInt(s.slice(i + 1), 10);
  let out;
  if (e >= -4 && e < 16) {
    if (e >= 0) {
      const ip = d.slice(0, e + 1).padEnd(e + 1, "0");
      const fp = d.slice(e + 1);
      out = ip + "." + (fp || "0");
    } else {
      out = "0." + "0".repeat(-e - 1) + d;
    }
  } else {
    out = d[0] + (d.length > 1 ? "." + d.slice(1) : "") + "e" + expText(e);
  }
  return (neg ? "-" : "") + out;
}

// An integer for json.dumps (a JS number is written as a Python float).
export class PyInt {
  constructor(v) { this.v = v; }
}
export const int = (v) => new PyInt(v);

function quote(s) {
  let out = '"';
  for (let k = 0; k < s.length; k++) {
    const c = s.charCodeAt(k);
    const ch = s[k];
    if (ch === '"') out += '\\"';
    else if (ch === "\\") out += "\\\\";
    else if (ch === "\n") out += "\\n";
    else if (ch === "\r") out += "\\r";
    else if (ch === "\t") out += "\\t";
    else if (ch === "\b") out += "\\b";
    else if (ch === "\f") out += "\\f";
    else if (c < 0x20 || c > 0x7e) out += "\\u" + c.toString(16).padStart(4, "0");
    else out += ch;
  }
  return out + '"';
}

// Python json.dumps(value, allow_nan=False) with its default separators.
export function dumps(v) {
  if (v === null || v === undefined) return "null";
  if (v instanceof PyInt) return String(v.v);
  if (typeof v === "boolean") return v ? "true" : "false";
  if (typeof v === "number") {
    if (!Number.isFinite(v)) throw new Error("Out of range float values are not JSON compliant");
    return repr(v);
  }
  if (typeof v === "string") return quote(v);
  if (Array.isArray(v)) return "[" + v.map(dumps).join(", ") + "]";
  return "{" + Object.keys(v).map((k) => quote(k) + ": " + dumps(v[k])).join(", ") + "}";
}

// Python str.isprintable() escapes of export.line_text: control characters as \n, \r, \t, \xNN, \uNNNN.
export function lineText(s) {
  let out = "";
  for (const ch of String(s)) {
    const c = ch.codePointAt(0);
    if (c === 10) out += "\\n";
    else if (c === 13) out += "\\r";
    else if (c === 9) out += "\\t";
    else if (c < 0x20 || (c >= 0x7f && c < 0xa0)) out += "\\x" + c.toString(16).padStart(2, "0");
    else if (c === 0x2028 || c === 0x2029 || c === 0xad) out += "\\u" + c.toString(16).padStart(4, "0");
    else out += ch;
  }
  return out;
}

// Python's repr() of a str (the quotes it picks, its escapes of the usual characters).
export function pyRepr(s) {
  const q = s.includes("'") && !s.includes('"') ? '"' : "'";
  let out = q;
  for (const ch of s) {
    const c = ch.codePointAt(0);
    if (ch === q || ch === "\\") out += "\\" + ch;
    else if (ch === "\n") out += "\\n";
    else if (ch === "\r") out += "\\r";
    else if (ch === "\t") out += "\\t";
    else if (c < 0x20 || c === 0x7f) out += "\\x" + c.toString(16).padStart(2, "0");
    else out += ch;
  }
  return out + q;
}
