;;; mode-test.el --- Batch test of dcml-mode without a server: word lists, font-lock, indentation -*- lexical-binding: t; -*-

;; emacs --batch -Q -l editors/emacs/dcml-mode.el -l editors/emacs/test/dcml-test-harness.el -l editors/emacs/test/mode-test.el
;; Environment: DCML_TEST_OUT (JSON written here); DCML_TEST_FONTLOCK (a file: the face at the first
;; non-blank character of each of its lines is reported); DCML_TEST_COLUMNS (a file: the face at every
;; character of each line, and the syntax class of `[' and `]'); DCML_TEST_INDENT (files, separated by the path
;; separator: each loses the indentation of its code lines, is re-indented with `indent-region', and is
;; written to FILE.out).

;;; Code:

(defun dcml-test-face-name (face)
  (cond ((null face) "nil")
        ((symbolp face) (symbol-name face))
        ((consp face) (mapconcat #'dcml-test-face-name face " "))
        (t (format "%S" face))))

(condition-case err
    (progn
      (dcml-test-put 'keywords (vconcat dcml-keywords))
      (dcml-test-put 'functions (vconcat dcml-functions))
      (dcml-test-put 'constants (vconcat dcml-constants))
      (dcml-test-put 'auto_mode (and (assoc-default "model.dcml" auto-mode-alist #'string-match) t))
      (let ((file (getenv "DCML_TEST_FONTLOCK")))
        (when file
          (with-current-buffer (find-file-noselect file)
            (dcml-test-put 'major_mode (symbol-name major-mode))
            (font-lock-ensure)
            (let (lines)
              (goto-char (point-min))
              (while (not (eobp))
                (skip-chars-forward " \t")
                (push (vector (buffer-substring-no-properties (line-beginning-position) (line-end-position))
                              (dcml-test-face-name (get-text-property (point) 'face)))
                      lines)
                (forward-line 1))
              (dcml-test-put 'faces (vconcat (nreverse lines))))
            ;; Comment commands use // comments.
            (dcml-test-put 'comment_start comment-start))))
      (let ((file (getenv "DCML_TEST_COLUMNS")))
        (when file
          (with-current-buffer (find-file-noselect file)
            (font-lock-ensure)
            (let (lines)
              (goto-char (point-min))
              (while (not (eobp))
                (let (faces)
                  (while (not (eolp))
                    (push (dcml-test-face-name (get-text-property (point) 'face)) faces)
                    (forward-char 1))
                  (push (vconcat (nreverse faces)) lines))
                (forward-line 1))
              (dcml-test-put 'columns (vconcat (nreverse lines))))
            (dcml-test-put 'brackets (string (char-syntax ?\[) (char-syntax ?\]))))))
      (dolist (file (split-string (or (getenv "DCML_TEST_INDENT") "") path-separator t))
        (with-current-buffer (find-file-noselect file)
          (goto-char (point-min))
          (while (not (eobp))
            ;; Code lines lose their indentation; comment lines keep theirs.
            (unless (or (nth 4 (syntax-ppss (line-beginning-position)))
                        (looking-at "[ \t]*/[/*]"))
              (delete-horizontal-space))
            (forward-line 1))
          (indent-region (point-min) (point-max))
          (write-region (point-min) (point-max) (concat file ".out") nil 'quiet)))
      (dcml-test-finish 0))
  (error
   (dcml-test-put 'lisp_error (error-message-string err))
   (dcml-test-finish 3)))

;;; mode-test.el ends here
