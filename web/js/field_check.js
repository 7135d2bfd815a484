// Refusing a field beside the field: an emptied or non-numeric entry is no value (Number('') would
// quietly make it 0), so the action stops before any request, the field is marked
// (aria-invalid, described by the message) and the message stands right after it, until the
// field is edited.

const MESSAGE_CLASS = 'field-error';

function messageFor(input) {
  let m = input.nextElementSibling;
  if (m && m.classList.contains(MESSAGE_CLASS)) return m;
  m = document.createElement('span');
  m.className = MESSAGE_CLASS;
  m.id = `field-error-${Math.random().toString(36).slice(2, 10)}`;
  m.setAttribute('role', 'alert');
  input.after(m);
  input.addEventListener('input', () => clearFieldError(input), { once: true });
  return m;
}

export function showFieldError(input, text) {
  const m = messageFor(input);
  m.textContent = text;
  input.setAttribute('aria-invalid', 'true');
  input.setAttribute('aria-describedby', m.id);
}

export function clearFieldError(input) {
  const m = input.nextElementSibling;
  if (m && m.classList.contains(MESSAGE_CLASS)) m.remove();
  input.removeAttribute('aria-invalid');
  input.removeAttribute('aria-describedby');
}

// The number in a field, or the reason there is none: {value} or {error}. A type=number input
// shows typed text it cannot read but reports it as '' with validity.badInput.
export function readNumber(input, { unit = 'm', optional = false, min = -Infinity, max = Infinity } = {}) {
  const text = input.value.trim();
  if (input.validity && input.validity.badInput) return { error: `not a number: enter ${unit === 's' ? 'seconds' : `a number in ${unit}`}` };
  if (text === '') return optional ? { value: null } : { error: `empty: enter a number in ${unit}` };
  const v = Number(text);
  if (!Number.isFinite(v)) return { error: `not a number: enter a number in ${unit}` };
  if (v < min || v > max) return { error: `out of range: ${min} to ${max} ${unit}` };
  return { value: v };
}

// Checks each [input, check] pair (check(input) -> error text or ''), marks every bad one and
// returns how many there were; clears the marks of the good ones.
export function checkFields(pairs) {
  let bad = 0;
  for (const [input, check] of pairs) {
    const error = check(input);
    if (error) { showFieldError(input, error); bad += 1; } else clearFieldError(input);
  }
  return bad;
}

export const numberCheck = (opts) => (input) => readNumber(input, opts).error || '';
export const textCheck = (what) => (input) => (input.value.trim() === '' ? `empty: enter ${what}` : '');
