/** Drops a file onto the element matching `selector`, as a person dragging it from the desktop would. */
export async function drop_file(page, selector, name, text) {
	await page.evaluate(
		([sel, fileName, body]) => {
			const transfer = new DataTransfer();
			transfer.items.add(new File([body], fileName, { type: 'text/plain' }));
			const target = document.querySelector(sel);
			for (const type of ['dragenter', 'dragover', 'drop'])
				target.dispatchEvent(new DragEvent(type, { dataTransfer: transfer, bubbles: true, cancelable: true }));
		},
		[selector, name, text],
	);
}
