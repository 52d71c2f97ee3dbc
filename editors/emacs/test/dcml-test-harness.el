;;; dcml-test-harness.el --- What the batch tests share: the report, finishing, waiting -*- lexical-binding: t; -*-

;; Loaded before each test script (tests/test_editors_emacs.py: emacs --batch -Q -l dcml-mode.el -l this -l SCRIPT).
;; A script puts what it saw into the report with `dcml-test-put' and ends with `dcml-test-finish', which writes
;; the report as JSON to DCML_TEST_OUT (the pytest test asserts on it).

;;; Code:

(require 'json)

(defvar dcml-test-report nil "What the test saw, written as JSON at the end.")

(defun dcml-test-put (key value)
  (setq dcml-test-report (cons (cons key value) dcml-test-report)))

(defun dcml-test-finish (code)
  "Write the report (with the messages seen) and exit with CODE, shutting down any server first."
  (dcml-test-put 'messages (with-current-buffer (messages-buffer) (buffer-string)))
  (with-temp-file (getenv "DCML_TEST_OUT")
    (insert (json-encode dcml-test-report)))
  (when (fboundp 'eglot-shutdown-all)
    (ignore-errors (eglot-shutdown-all)))
  (kill-emacs code))

(defun dcml-test-wait (predicate timeout)
  "Process events until PREDICATE holds or TIMEOUT seconds pass; the last value of PREDICATE."
  (let ((deadline (+ (float-time) timeout)) value)
    (while (and (not (setq value (funcall predicate))) (< (float-time) deadline))
      (accept-process-output nil 0.05))
    value))

(defun dcml-test-require-eglot ()
  "Load eglot. `emacs -Q' skips Debian's site start: make the elpa-eglot package (and its newer project,
xref) loadable first."
  (unless (locate-library "eglot")
    (dolist (dir (file-expand-wildcards "/usr/share/emacs/site-lisp/elpa/*"))
      (when (file-directory-p dir)
        (add-to-list 'load-path dir))))
  (require 'eglot))

(provide 'dcml-test-harness)
;;; dcml-test-harness.el ends here
