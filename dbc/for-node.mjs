// Writes the DBC of one unit, or of several units on one bus, from dbc/psocal.dbc (which
// describes node 0): every message identifier gets the node id in its low four bits, in
// every statement that names a message (BO_, CM_ BO_/SG_, BA_ ... BO_/SG_, VAL_,
// SIG_VALTYPE_, BO_TX_BU_, SG_MUL_VAL_, SIG_GROUP_). Messages are read from the file, so
// frames added to psocal.dbc appear in every generated DBC without changing this script.
//
// usage: node dbc/for-node.mjs NODE [psocal.dbc] > psocal_nodeN.dbc
//        node dbc/for-node.mjs 0-15 [psocal.dbc] > psocal_bus.dbc   (names get _nN)
// Node.js standard library only.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const MESSAGE_REF = /^(BO_|CM_ BO_|CM_ SG_|VAL_|SIG_VALTYPE_|BO_TX_BU_|SG_MUL_VAL_|SIG_GROUP_|BA_ "[^"]*" BO_|BA_ "[^"]*" SG_) (\d+)(.*)$/s;
const NODE_MASK = 0x0f;

function fail(message) {
  console.error(`for-node.mjs: ${message}`);
  process.exit(2);
}

/** Splits the file into statements; a quoted string may span lines. */
function statements(text) {
  const out = [];
  let current = '';
  let quoted = false;
  for (const line of text.split('\n')) {
    current = current === '' && !quoted ? line : `${current}\n${line}`;
    for (const c of line) if (c === '"') quoted = !quoted;
    if (!quoted) {
      out.push(current);
      current = '';
    }
  }
  if (quoted) fail('unterminated string');
  return out;
}

function parseNodes(spec) {
  const range = /^(\d+)-(\d+)$/.exec(spec);
  const nodes = range ? [] : [Number(spec)];
  if (range) for (let n = Number(range[1]); n <= Number(range[2]); ++n) nodes.push(n);
  if (nodes.length === 0 || nodes.some((n) => !Number.isInteger(n) || n < 0 || n > 15)) {
    fail(`node "${spec}" is not 0-15 or a range such as 0-15`);
  }
  return nodes;
}

function main() {
  const [spec, dbcArg] = process.argv.slice(2);
  if (spec === undefined) fail('usage: node dbc/for-node.mjs NODE|FIRST-LAST [psocal.dbc]');
  const nodes = parseNodes(spec);
  const here = path.dirname(fileURLToPath(import.meta.url));
  const source = fs.readFileSync(dbcArg ?? path.join(here, 'psocal.dbc'), 'ascii');
  const several = nodes.length > 1;
  // Message names, so that a combined DBC can suffix them (identifier -> name).
  const names = new Map();
  for (const m of source.matchAll(/^BO_ (\d+) (\w+):/gm)) {
    const id = Number(m[1]);
    if ((id & NODE_MASK) !== 0) fail(`message ${m[2]} (${id}) is not a node-0 identifier`);
    names.set(id, m[2]);
  }
  if (names.size === 0) fail('no messages (BO_) found');

  const readdress = (statement, node) => {
    const m = MESSAGE_REF.exec(statement);
    const id = Number(m[2]);
    if (!names.has(id)) fail(`"${statement.slice(0, 40)}..." names an unknown message ${id}`);
    let rest = m[3];
    if (several && m[1] === 'BO_') rest = rest.replace(/^ (\w+):/, ` $1_n${node}:`);
    return `${m[1]} ${id | node}${rest}`;
  };
  const out = [];
  const all = statements(source);
  for (let i = 0; i < all.length; ++i) {
    const s = all[i];
    if (/^BO_ \d+/.test(s)) {
      // A message block: BO_ and its SG_ lines, repeated for every node.
      let end = i + 1;
      while (end < all.length && /^\s+SG_ /.test(all[end])) ++end;
      for (const node of nodes) {
        out.push(readdress(s, node), ...all.slice(i + 1, end));
        if (several) out.push('');
      }
      if (several && out[out.length - 1] === '' && all[end] === '') out.pop();
      i = end - 1;
    } else if (MESSAGE_REF.test(s)) {
      for (const node of nodes) out.push(readdress(s, node));
    } else if (/^CM_ "/.test(s)) {
      const which = several ? `nodes ${nodes[0]}-${nodes[nodes.length - 1]}` : `node ${nodes[0]}`;
      out.push(`CM_ "psocal CAN protocol, ${which}: generated from psocal.dbc by dbc/for-node.mjs ` +
               `(identifier = (function << 4) | node${several ? '; message names end in _n<node>' : ''}). ` +
               'All signals little-endian (Intel). See docs/can-protocol.md.";');
    } else {
      out.push(s);
    }
  }
  process.stdout.write(out.join('\n'));
}

main();
