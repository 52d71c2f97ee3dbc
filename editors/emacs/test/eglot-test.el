;;; eglot-test.el --- Batch test: dcml-mode + eglot against the real dcml-lsp -*- lexical-binding: t; -*-

;; emacs --batch -Q -l editors/emacs/dcml-mode.el -l editors/emacs/test/dcml-test-harness.el -l editors/emacs/test/eglot-test.el
;; Environment: DCML_TEST_FILE (a .dcml file with an error), DCML_TEST_OUT (JSON written here),
;; DCML_TEST_HOVER ("LINE:CHARACTER", 0-based), DCML_LSP_CMD (JSON list; default: dcml-lsp --stdio),
;; DCML_TEST_TIMEOUT (seconds, default 20).

;;; Code:

(dcml-test-require-eglot)
(require 'flymake)

(condition-case err
    (let* ((timeout (string-to-number (or (getenv "DCML_TEST_TIMEOUT") "20")))
           (cmd (getenv "DCML_LSP_CMD"))
           (file (getenv "DCML_TEST_FILE"))
           (hover (mapcar #'string-to-number (split-string (or (getenv "DCML_TEST_HOVER") "0:0") ":"))))
      (dcml-test-put 'emacs emacs-version)
      (dcml-test-put 'eglot (or (ignore-errors (package-get-version)) (and (boundp 'eglot--version) eglot--version)
                                (locate-library "eglot")))
      (when (and cmd (not (string= cmd "")))
        (setq dcml-lsp-command (append (json-read-from-string cmd) nil)))
      (dcml-test-put 'server_program (funcall (cdr (assq 'dcml-mode eglot-server-programs)) nil))
      (find-file file)
      (dcml-test-put 'major_mode (symbol-name major-mode))
      (apply #'eglot (eglot--guess-contact))
      (dcml-test-put 'connected (and (dcml-test-wait #'eglot-current-server timeout) t))
      (dcml-test-put 'managed (and (eglot-managed-p) t))
      (dcml-test-wait #'flymake-diagnostics timeout)
      (dcml-test-put 'diagnostics
                     (vconcat
                      (mapcar (lambda (d)
                                (list (cons 'line (line-number-at-pos (flymake-diagnostic-beg d)))
                                      (cons 'column (save-excursion (goto-char (flymake-diagnostic-beg d))
                                                                    (current-column)))
                                      (cons 'type (format "%s" (flymake-diagnostic-type d)))
                                      (cons 'text (flymake-diagnostic-text d))))
                              (flymake-diagnostics))))
      ;; Hover, through eglot's own connection.
      (goto-char (point-min))
      (forward-line (nth 0 hover))
      (forward-char (nth 1 hover))
      (let* ((answer (jsonrpc-request (eglot--current-server-or-lose) :textDocument/hover
                                      (eglot--TextDocumentPositionParams)))
             (contents (plist-get answer :contents)))
        (dcml-test-put 'hover (if (stringp contents) contents (plist-get contents :value)))
        (dcml-test-put 'hover_kind (and (listp contents) (plist-get contents :kind)))
        (dcml-test-put 'markdown_mode (and (fboundp 'gfm-view-mode) t))
        (dcml-test-put 'hover_formats
                       (plist-get (plist-get (plist-get (eglot-client-capabilities (eglot-current-server))
                                                        :textDocument)
                                             :hover)
                                  :contentFormat)))
      ;; Completion, as completion-at-point asks for it.
      (let* ((capf (eglot-completion-at-point))
             (table (and capf (nth 2 capf))))
        (dcml-test-put 'completion (vconcat (and table (all-completions "" table)))))
      ;; Code generation shown by `dcml-preview', on a file without errors.
      (let ((preview-file (getenv "DCML_TEST_PREVIEW_FILE")))
        (when preview-file
          (find-file preview-file)
          (dcml-test-put 'preview_managed (and (dcml-test-wait #'eglot-managed-p timeout) t))
          (with-current-buffer (dcml-preview "python")
            (dcml-test-put 'preview_mode (symbol-name major-mode))
            (dcml-test-put 'preview_text (buffer-string)))))
      ;; The code actions eglot offers (`eglot-code-actions' on a region) over `delta' at each of
      ;; DCML_TEST_ACTIONS_AT ("LINE:COLUMN;...", 0-based), once the server's diagnostics are in.
      (let ((actions-file (getenv "DCML_TEST_ACTIONS_FILE")))
        (when actions-file
          (find-file actions-file)
          (dcml-test-wait #'eglot-managed-p timeout)
          (flymake-start)  ; flymake defers its start to a command loop, which batch mode does not run
          (dcml-test-wait #'flymake-diagnostics timeout)
          (dcml-test-put 'actions_diagnostics
                         (vconcat (mapcar (lambda (d) (list (cons 'line (1- (line-number-at-pos
                                                                              (flymake-diagnostic-beg d))))
                                                            (cons 'text (flymake-diagnostic-text d))))
                                          (flymake-diagnostics))))
          (dcml-test-put 'actions
                         (vconcat
                          (mapcar (lambda (at)
                                    (let ((where (mapcar #'string-to-number (split-string at ":"))))
                                      (goto-char (point-min))
                                      (forward-line (nth 0 where))
                                      (forward-char (nth 1 where))
                                      (vconcat (mapcar (lambda (action) (plist-get action :title))
                                                       (eglot-code-actions (point) (+ (point) 5))))))
                                  (split-string (getenv "DCML_TEST_ACTIONS_AT") ";"))))))
      ;; `dcml-lens' on a file without errors: the user picks "Generate…" among the model's lenses, then
      ;; DCML_TEST_LENS_TARGET among the targets it offers; what is asked and what is written are reported.
      (let ((lens-file (getenv "DCML_TEST_LENS_FILE")))
        (when lens-file
          (find-file lens-file)
          (dcml-test-put 'lens_managed (and (dcml-test-wait #'eglot-managed-p timeout) t))
          (goto-char (point-max))
          (let ((asked nil))
            (cl-letf (((symbol-function 'completing-read)
                       (lambda (prompt collection &rest _)
                         (let ((items (mapcar (lambda (c) (if (consp c) (car c) c)) collection)))
                           (push (list (cons 'prompt prompt) (cons 'items (vconcat items))) asked)
                           (or (seq-find (lambda (item) (string-prefix-p "Generate" item)) items)
                               (seq-find (lambda (item) (equal item (getenv "DCML_TEST_LENS_TARGET"))) items)
                               "")))))
              (dcml-test-put 'lens_written (vconcat (dcml-lens))))
            (dcml-test-put 'lens_asked (vconcat (nreverse asked))))))
      ;; dcml-simulate and dcml-analyze on a model a scenario names: the summary in *DCML Simulate*.
      (let ((motion-file (getenv "DCML_TEST_MOTION_FILE")))
        (when motion-file
          (find-file motion-file)
          (dcml-test-put 'motion_managed (and (dcml-test-wait #'eglot-managed-p timeout) t))
          (goto-char (point-max))
          (with-current-buffer (dcml-simulate)
            (dcml-test-put 'simulate_text (buffer-string)))
          (dcml-test-put 'graphic (and (display-graphic-p) t))
          (dcml-test-put 'svg_buffers
                         (vconcat (delq nil (mapcar (lambda (b) (and (string-suffix-p ".svg" (buffer-name b))
                                                                     (buffer-name b)))
                                                    (buffer-list)))))
          (dcml-test-put 'svg_modes
                         (vconcat (delq nil (mapcar (lambda (b) (and (string-suffix-p ".svg" (buffer-name b))
                                                                     (with-current-buffer b
                                                                       (symbol-name major-mode))))
                                                    (buffer-list)))))
          (with-current-buffer "*DCML Simulate*"
            (let ((inhibit-read-only t)) (erase-buffer)))
          ;; The Simulate lens, through `dcml-lens': the same summary, for the lens's model and scenario.
          (cl-letf (((symbol-function 'completing-read)
                     (lambda (_prompt collection &rest _)
                       (or (seq-find (lambda (c) (equal c "Simulate")) (mapcar #'car collection)) ""))))
            (with-current-buffer (dcml-lens)
              (dcml-test-put 'lens_simulate_text (buffer-string))))
          (with-current-buffer (dcml-analyze "theta=0.5")
            (dcml-test-put 'analyze_text (buffer-string)))
          (when (getenv "DCML_TEST_PLAN")  ; the scenario comes from the server's Plan lens
            (with-current-buffer (dcml-plan)
              (dcml-test-put 'plan_text (buffer-string))))))
      (dcml-test-finish 0))
  (error
   (dcml-test-put 'lisp_error (error-message-string err))
   (dcml-test-finish 3)))

;;; eglot-test.el ends here
