// Asks before an action that cannot be undone, in the page: a modal <dialog> that names what will
// happen. Not window.confirm: that one blocks the page (and the tests driving it), cannot say which
// button is the dangerous one, and looks like the browser rather than the dashboard. The dialog
// keeps the focus inside it, starts on Cancel, and Escape cancels; the focus returns to the button
// that asked.

// dialog: the page's #confirm-dialog ({title, text} filled in here). Resolves true only when the
// confirming button was pressed.
export function askToConfirm(dialog, { title, text, confirmLabel }) {
  if (dialog.open) return Promise.resolve(false); // one question at a time
  dialog.querySelector('[data-part="title"]').textContent = title;
  dialog.querySelector('[data-part="text"]').textContent = text;
  const ok = dialog.querySelector('button[value="confirm"]');
  ok.textContent = confirmLabel;
  dialog.returnValue = '';
  return new Promise((resolve) => {
    dialog.addEventListener('close', () => resolve(dialog.returnValue === 'confirm'), { once: true });
    dialog.showModal();
    dialog.querySelector('button[value="cancel"]').focus();
  });
}
