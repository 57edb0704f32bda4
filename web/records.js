// ROS echoes as rows, a port of python/trical/records.py (tests/web compares the two on the corpus):
// `rostopic echo` (ROS 1) and `ros2 topic echo` (ROS 2) print one message a record, `key: value` lines
// indented by nesting, records ended by `---`. recordsAsRows turns them into a CSV text with the same line
// numbers: the first record's first line the header (the number leaves by their path, magnetic_field.x; a
// stamp's seconds and nanoseconds one column `header.stamp [s]`), each record's second line its row, every
// other line blank. Lists and strings are left out; a record whose leaves differ from the first one's
// becomes a `#` comment line. Text here is bytes as Latin-1 characters, one a byte, as the reader keeps it.

const SEPARATOR = /^---[ \t]*$/gm;
const KEYED = /^ *[A-Za-z_][A-Za-z0-9_]*:(?:[ \t].*)?$/gm;
const ITEM = /^ *- /gm;
const BLANK = /^[ \t]*$/gm;
const LINE = /^( *)([A-Za-z_][A-Za-z0-9_]*):[ \t]*(.*?)[ \t]*$/s;
// what Python's float() reads of bytes (ASCII blanks around, '_' between digits, nan and inf)
const FLOAT = /^[ \t\n\r\x0b\x0c]*[-+]?(?:(?:\d(?:_?\d)*(?:\.(?:\d(?:_?\d)*)?)?|\.\d(?:_?\d)*)(?:[eE][-+]?\d(?:_?\d)*)?|nan|inf|infinity)[ \t\n\r\x0b\x0c]*$/i;
// (seconds, nanoseconds) leaf names of a stamp: ROS 1's time, ROS 2's builtin_interfaces/Time
const STAMPS = [["secs", "nsecs"], ["sec", "nanosec"]];

const count = (re, text) => (text.match(re) || []).length;

// The CSV text (bytes as Latin-1) of an echo's records, or null when text is not one: at least two `---`
// lines, and nine in ten of its other lines that are not blank `key: value` lines or list items.
export function recordsAsRows(text) {
  if (!text.includes("---")) return null;
  const separators = count(SEPARATOR, text);
  const structured = count(KEYED, text) + count(ITEM, text);
  const blank = count(BLANK, text) - 1; // the empty match after the final newline
  const lines = count(/\n/g, text);
  if (!(separators >= 2 && structured >= 0.9 * (lines - blank - separators))) return null;
  const all = text.split("\n").slice(0, -1); // the text ends with a newline
  const ends = [];
  all.forEach((line, i) => { if (line.replace(/[ \t]+$/, "") === "---") ends.push(i); });
  const out = new Array(all.length).fill("");
  let names = null;
  const firsts = [0, ...ends.map((i) => i + 1)], lasts = [...ends, all.length];
  firsts.forEach((first, r) => {
    const record = all.slice(first, lasts[r]);
    if (!record.some((line) => /[^ \t\r\x0b\x0c]/.test(line))) return; // Python's bytes.strip()
    const found = leaves(record);
    if (names === null && record.length >= 2 && found.length) {
      names = found.map(([name]) => name);
      out[first] = names.join(",");
    }
    if (record.length < 2) return;
    if (names !== null && found.length === names.length && found.every(([name], k) => name === names[k])) {
      out[first + 1] = found.map(([, value]) => value).join(",");
    } else {
      out[first + 1] = "# a record with other fields";
    }
  });
  return out.map((line) => line + "\n").join("");
}

// [path, number text] of the record's number leaves, in order; a stamp's (secs, nsecs) as one leaf
// `PATH [s]` in seconds.
function leaves(record) {
  const found = [], stack = [];
  for (const line of record) {
    const m = LINE.exec(line);
    if (m === null) continue; // a list item, a separator, a blank line
    const indent = m[1].length, key = m[2], value = m[3];
    while (stack.length && stack[stack.length - 1][0] >= indent) stack.pop();
    if (value === "") { stack.push([indent, key]); continue; }
    if (!FLOAT.test(value)) continue; // a string (frame_id), a list (a covariance)
    found.push([[...stack.map(([, k]) => k), key].join("."), value]);
  }
  const merged = [];
  for (const [path, value] of found) {
    const dot = path.lastIndexOf(".");
    const head = dot >= 0 ? path.slice(0, dot) : "", leaf = path.slice(dot + 1);
    const stamp = STAMPS.find(([secs, nsecs]) => leaf === nsecs && merged.length &&
      merged[merged.length - 1][0] === (head ? head + "." : "") + secs);
    if (stamp) {
      const whole = merged.pop()[1];
      const digits = (s) => /^[0-9]+$/.test(s);
      merged.push([(head || "stamp") + " [s]", digits(whole) && digits(value) ? whole + "." + value.padStart(9, "0") : whole]);
    } else {
      merged.push([path, value]);
    }
  }
  return merged;
}
