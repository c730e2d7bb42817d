/**
 * A small reader of ONNX files (protobuf), enough to see what a graph takes and computes without
 * trusting the manifest: its input and output names, the nodes (op type, inputs) and the
 * initializers' shapes. onnx.proto field numbers: ModelProto.graph = 7; GraphProto.node = 1,
 * initializer = 5, input = 11, output = 12; NodeProto.input = 1, op_type = 4;
 * TensorProto.dims = 1, name = 8; ValueInfoProto.name = 1.
 *
 *   const graph = read_onnx_graph(bytes);
 *   graph.inputs;                    // ['latent', 'style']
 *   multiply_adds_per_step(graph);   // per row of the sequence: LSTM W and R, MatMul/Gemm weights
 */

export interface OnnxNode {
	opType: string;
	inputs: string[];
}

export interface OnnxGraph {
	inputs: string[]; // what a session is fed (an initializer listed as an input too is not)
	outputs: string[];
	nodes: OnnxNode[];
	initializers: Map<string, number[]>; // name → dims
}

/** The fields of one protobuf message: field number → raw values (varints as numbers, length-delimited as bytes). */
function fields(bytes: Uint8Array): Map<number, (number | Uint8Array)[]> {
	const out = new Map<number, (number | Uint8Array)[]>();
	let p = 0;
	const varint = (): number => {
		let value = 0,
			scale = 1;
		for (;;) {
			if (p >= bytes.length) throw new Error('onnx: truncated varint');
			const b = bytes[p++];
			value += (b & 0x7f) * scale;
			if (b < 0x80) return value;
			scale *= 128;
		}
	};
	while (p < bytes.length) {
		const key = varint(),
			field = Math.floor(key / 8),
			wire = key % 8;
		let value: number | Uint8Array;
		if (wire === 0) value = varint();
		else if (wire === 1) {
			value = NaN;
			p += 8;
		} // fixed64: not needed here
		else if (wire === 5) {
			value = NaN;
			p += 4;
		} // fixed32
		else if (wire === 2) {
			const length = varint();
			if (p + length > bytes.length) throw new Error('onnx: truncated field');
			value = bytes.subarray(p, p + length);
			p += length;
		} else throw new Error(`onnx: unsupported wire type ${wire}`);
		if (!out.has(field)) out.set(field, []);
		out.get(field)!.push(value);
	}
	return out;
}

const text = (b: number | Uint8Array): string => new TextDecoder().decode(b as Uint8Array);
const messages = (f: Map<number, (number | Uint8Array)[]>, n: number): Map<number, (number | Uint8Array)[]>[] =>
	(f.get(n) ?? []).map((b) => fields(b as Uint8Array));

/** int64 dims, packed (one length-delimited field) or not (one varint each). */
function dims(tensor: Map<number, (number | Uint8Array)[]>): number[] {
	return (tensor.get(1) ?? []).flatMap((v) => {
		if (typeof v === 'number') return [v];
		const packed: number[] = [];
		let value = 0,
			scale = 1;
		for (const b of v) {
			value += (b & 0x7f) * scale;
			if (b < 0x80) {
				packed.push(value);
				value = 0;
				scale = 1;
			} else scale *= 128;
		}
		return packed;
	});
}

export function read_onnx_graph(bytes: Uint8Array): OnnxGraph {
	const graph = messages(fields(bytes), 7)[0];
	if (graph === undefined) throw new Error('onnx: no graph');
	const nodes = messages(graph, 1).map((node) => ({
		opType: text(node.get(4)![0]),
		inputs: (node.get(1) ?? []).map(text),
	}));
	const initializers = new Map(
		messages(graph, 5).map((tensor) => [text(tensor.get(8)![0]), dims(tensor)] as [string, number[]]),
	);
	const names = (field: number): string[] => messages(graph, field).map((value) => text(value.get(1)![0]));
	return { inputs: names(11).filter((name) => !initializers.has(name)), outputs: names(12), nodes, initializers };
}

const product = (values: number[]): number => values.reduce((a, b) => a * b, 1);

/**
 * Multiply-adds per step of the sequence (per generated frame): an LSTM's input and
 * recurrent weights W [dirs, 4H, in] and R [dirs, 4H, H], each MatMul or Gemm by a weight
 * initializer [K, N]; biases and activations are not counted.
 */
export function multiply_adds_per_step(graph: OnnxGraph): { total: number; counted: Record<string, number> } {
	const counted: Record<string, number> = {};
	let total = 0;
	for (const node of graph.nodes) {
		const weights =
			node.opType === 'LSTM'
				? [node.inputs[1], node.inputs[2]]
				: node.opType === 'MatMul' || node.opType === 'Gemm'
					? [node.inputs[1]]
					: [];
		for (const name of weights) {
			const shape = graph.initializers.get(name);
			if (shape === undefined) throw new Error(`onnx: ${node.opType} input ${name} is not an initializer`);
			total += product(shape);
			counted[node.opType] = (counted[node.opType] ?? 0) + 1;
		}
	}
	return { total, counted };
}
